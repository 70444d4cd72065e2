"""How the robust presets' ADRC gains were found (not part of CI; 78 s on 2 cores with issue 13's engine).

A random search, log-uniform over the ranges below, of the tuned Simulation 1's gains on the robustness study's
200 draws of seed 0 (quadform.robustness.draws); each set is scored by its number of diverged draws, then the
95th percentile of the x/y steady-state peak-to-peak error. The best of 80 sets (rng seed 6) is printed. The
robust presets keep its outer ESO betas, attitude TDs and roll/pitch gains and the tuned values of everything
else: the inner ESO betas and k_z moved the score by < 2 % when it was chosen (by 10 %, 341 -> 307 mm, since the
normals by inversion of issue 13, which left the search's choice the same), and its outer k_x/k_y (4.5 / 11.8) made
the ideal formation never settle (README, "ADRC against the controllers people fly"). A second search of 60 sets (seed 7)
that also drew the tilt limit from 25, 30, 35 deg found nothing without divergence.

    .venv/bin/python scripts/robust_search.py [SETS] [RNG_SEED]
"""

from __future__ import annotations

import sys

import numpy as np

from quadform import robustness, run_batch


def gain_set(rng: np.random.Generator) -> dict:
    def lu(a: float, b: float) -> float:
        return float(np.exp(rng.uniform(np.log(a), np.log(b))))

    k1, k2, b1, b2 = lu(4, 12), lu(6, 40), lu(40, 140), lu(200, 1500)
    rxi, kphi, s, kz = lu(10, 50), lu(8, 25), lu(0.3, 1.0), lu(3, 10)
    return {"control.outer.beta_01": round(b1), "control.outer.beta_02": round(b2),
            "control.outer.k_x1": round(k1, 1), "control.outer.k_y1": round(k1, 1),
            "control.outer.k_x2": round(k2, 1), "control.outer.k_y2": round(k2, 1),
            "control.td.r_xi": round(rxi, 1), "control.td.r_omega": round(2 * rxi, 1),
            **{f"control.inner.k_{a}{i}": round(kphi, 1) for a in ("phi", "theta") for i in (1, 2)},
            "control.inner.beta_1": round(200 * s), "control.inner.beta_2": round(600 * s),
            "control.inner.beta_3": round(2000 * s), "control.inner.k_z1": round(kz, 1),
            "control.inner.k_z2": round(kz, 1)}


def main(sets: int = 80, seed: int = 6) -> None:
    draws = robustness.draws(200, 0)
    rng = np.random.default_rng(seed)
    scored = []
    for _ in range(sets):
        gains = gain_set(rng)
        try:
            runs = run_batch("tracking", "tuned", [{**d, **gains} for d in draws], keep_arrays=False)
        except ValueError:  # an observer unstable at this period: refused by validation
            continue
        p2p = [None if r.diverged else max(r.metrics["axes"][a]["p2p_ss"] for a in "xy") for r in runs]
        scored.append((sum(v is None for v in p2p), robustness._percentile(p2p, 95), gains))
    scored.sort(key=lambda t: (t[0], t[1]))
    for diverged, p95, gains in scored[:5]:
        print(f"{diverged} diverged, p95 {p95 * 1000:.1f} mm: {gains}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
