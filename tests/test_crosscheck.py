"""Whole runs of the compiled engine against the independent NumPy reference (written from the paper)."""

import numpy as np
import pytest
import quadform
from quadform import reference as ref

#: Tolerances of the whole-run comparisons (max abs difference; state and reference [m, m/s, rad, rad/s], control
#: [N, N m], rotor speed [rad/s], lam [m]), about 10 x the largest difference measured (pytest -s prints them), rounded
#: up to a 1-2-5 value (issue 14).  The runs are deterministic.  These are other runs than those of
#: tests/test_crosscheck_baselines.py (ADRC with or without the ESO, not the baseline controllers), so they have
#: their own constants.
#: Simulation 1 (the three cases; largest of them): state 1.8e-14, control 8.0e-14, rotor speed 2.2e-12, reference
#: 3.5e-15 (tuned, 3 plant substeps, yaw across +-180 deg).
TOL_SIM1 = {"state": 2e-13, "control": 1e-12, "rotor_speed": 5e-11, "reference": 5e-14}
#: The diverging Simulation 1 run (stops at 0.05 s): state 8.3e-17.
TOL_SIM1_DIVERGING = {"state": 1e-15}
#: Simulation 2, tuned (with and without the predictor, with a leader failure, with a link outage; largest of them):
#: state 3.7e-13, reference 4.3e-14, control 5.5e-13, lam 1.2e-14; with the preset's acceleration_feedforward =
#: "rate" and leader_feedforward = "reference": state 2.1e-13, reference 3.2e-14, control 5.8e-13, lam 1.7e-14.
TOL_SIM2 = {"state": 5e-12, "reference": 5e-13, "control": 1e-11, "lam": 2e-13}
#: The paper formation over t <= 15 s (it diverges at 27.2 s and the runs part well before): state 1.4e-8.
TOL_SIM2_PAPER_EARLY = {"state": 2e-7}
#: Simulation 2, tuned, acceleration_feedforward = "rate" and leader_feedforward = "measured" (50 s): state 3.3e-13,
#: reference 4.7e-14, control 4.7e-13, lam 2.0e-14.
TOL_SIM2_FEEDFORWARD = {"state": 5e-12, "reference": 5e-13, "control": 5e-12, "lam": 5e-13}
#: Simulation 2, tuned, the leader circling (radius 5 m, 0.4 rad/s) with leader.yaw = "along_path",
#: leader_feedforward = "measured" and acceleration_feedforward = "derivative" (50 s; its yaw reaches 20 rad, the
#: attitude rates differ most): state 3.0e-12, reference 5.0e-13, control 8.4e-13, lam 1.2e-13.
TOL_SIM2_CIRCLE = {"state": 5e-11, "reference": 1e-11, "control": 1e-11, "lam": 2e-12}
#: The short runs of test_short_runs_with_the_new_choices_agree (largest of them): state 3.9e-13, reference 9.8e-14,
#: control 9.2e-14, lam 6.8e-14.
TOL_SIM2_NEW_CHOICES = {"state": 5e-12, "reference": 1e-12, "control": 1e-12, "lam": 1e-12}
#: The leader's yaw reference and yaw rate of the engine against the reference's trajectory (leader.yaw =
#: "along_path"): 8.9e-16 (the circle with w < 0), the others exactly equal.
TOL_LEADER_YAW = 1e-14


def _max_diff(name, fast, slow):
    """Largest absolute difference of two arrays (NaN where both are NaN ignored), printed."""
    fast, slow = np.asarray(fast, dtype=float), np.asarray(slow, dtype=float)
    assert fast.shape == slow.shape, name
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(slow), err_msg=name)
    d = np.abs(fast - slow)
    m = float(np.nanmax(d)) if np.isfinite(d).any() else 0.0
    print(f"  {name}: max abs difference {m:.2e}")
    return m


@pytest.mark.parametrize(
    "preset, eso, overrides",
    [
        ("paper", True, {}),
        ("paper", False, {}),
        ("tuned", True, {"sim.plant_substeps": 3, "sim.duration": 12.0, "initial.attitude_deg": [2.0, -3.0, 170.0],
                         "reference.psi_deg": -170.0}),
    ],
)
def test_simulation1_agrees_with_the_reference(preset, eso, overrides):
    fast = quadform.run_tracking(preset, eso=eso, overrides=overrides)
    slow = ref.simulate_tracking(fast.scenario, eso=eso)
    assert fast.state.shape == slow["state"].shape
    for name in ("state", "control", "rotor_speed", "reference"):
        assert _max_diff(name, getattr(fast, name), slow[name]) < TOL_SIM1[name], name
    np.testing.assert_array_equal(fast.t, slow["t"])
    assert fast.diverged_at == slow["diverged_at"]


def test_a_diverging_run_agrees_on_where_it_stops():
    # barely more thrust than the weight (a feasible vehicle) and rolling at 30 rad/s: it tips over
    overrides = {"sim.duration": 3.0, "plant.rotor_speed_max": 212.0, "initial.rates": [30.0, 0.0, 0.0]}
    fast = quadform.run_tracking("paper", overrides=overrides)
    slow = ref.simulate_tracking(fast.scenario)
    assert fast.diverged and slow["diverged_at"] is not None
    assert fast.diverged_at == pytest.approx(slow["diverged_at"])
    assert _max_diff("state", fast.state, slow["state"]) < TOL_SIM1_DIVERGING["state"]


@pytest.mark.parametrize("predictor, failure", [(True, None), (False, 20.0)])
def test_simulation2_agrees_with_the_reference(predictor, failure):
    fast = quadform.run_formation("tuned", predictor=predictor, leader_failure_at=failure)
    slow = ref.simulate_formation(fast.scenario, predictor=predictor, leader_failure_at=failure)
    assert fast.state.shape == slow["state"].shape
    for name in ("state", "reference", "control", "lam"):  # lam: NaN where the reference has NaN
        assert _max_diff(name, getattr(fast, name), slow[name]) < TOL_SIM2[name], name
    np.testing.assert_allclose(fast.lam_ref, slow["lam_ref"], atol=1e-12)
    np.testing.assert_array_equal(fast.leader, slow["leader"])


@pytest.mark.parametrize("lanes", [2, 4])
def test_simulation2_in_lanes_agrees_with_the_reference(lanes):
    """sim.lanes (docs/algorithm.md section 6): the vehicles in groups of 2 (a pair and one alone) or in one group
    of 4 lanes, one of them unused; a leader failure. The reference flies one vehicle at a time whatever
    sim.lanes is. Measured, the same for both (a lane's values do not depend on its group): state 7.6e-14,
    reference 1.5e-14, control 4.6e-13, lam 7.1e-15, within the scalar engine's TOL_SIM2."""
    fast = quadform.run_formation("tuned", leader_failure_at=20.0, overrides={"sim.lanes": lanes})
    assert fast.scenario["sim"]["lanes"] == lanes
    slow = ref.simulate_formation(fast.scenario, leader_failure_at=20.0)
    _compare_formation(fast, slow, TOL_SIM2)


def test_the_diverging_paper_formation_agrees_until_chaos_takes_over():
    fast = quadform.run_formation("paper")
    slow = ref.simulate_formation(fast.scenario)
    assert fast.diverged_at == pytest.approx(slow["diverged_at"])
    early = fast.t <= 15.0
    assert _max_diff("state (t <= 15 s)", fast.state[early], slow["state"][early]) < TOL_SIM2_PAPER_EARLY["state"]


def test_simulation2_with_a_link_outage_agrees_with_the_reference():
    """Vehicle 3's link down 20-22 s (no loss, no jitter): dead reckoning, the failsafe, the leash."""
    fast = quadform.run_formation("tuned", overrides={"events.link_outages": [[3, 20.0, 22.0]]})
    slow = ref.simulate_formation(fast.scenario)
    assert fast.state.shape == slow["state"].shape
    for name in ("state", "reference", "control"):
        assert _max_diff(name, getattr(fast, name), slow[name]) < TOL_SIM2[name], name
    np.testing.assert_array_equal(fast.failsafe, slow["failsafe"])
    assert slow["failsafe"][:, 2].any()  # the failsafe did engage


def _compare_formation(fast, slow, tol):
    assert fast.state.shape == slow["state"].shape
    assert fast.diverged_at is None and slow["diverged_at"] is None
    for name in ("state", "reference", "control", "lam"):  # lam: NaN where the reference has NaN
        assert _max_diff(name, getattr(fast, name), slow[name]) < tol[name], name
    np.testing.assert_allclose(fast.lam_ref, slow["lam_ref"], atol=1e-12)
    np.testing.assert_array_equal(fast.leader, slow["leader"])


_CIRCLE = {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4, "leader.yaw": "along_path"}


def test_simulation2_with_rate_feedforward_and_the_leader_feedforward_agrees():
    """The tuned Simulation 2 with u' = x2 ("rate") and g = f(lambda_ref, leader measured) (section 5)."""
    overrides = {"formation.acceleration_feedforward": "rate", "formation.leader_feedforward": "measured"}
    fast = quadform.run_formation("tuned", overrides=overrides)
    assert fast.scenario["formation"]["acceleration_feedforward"] == "rate"
    assert fast.scenario["formation"]["leader_feedforward"] == "measured"
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor)
    _compare_formation(fast, slow, TOL_SIM2_FEEDFORWARD)


def test_simulation2_with_a_circling_leader_facing_along_its_path_agrees():
    """The leader circling (radius 5 m, 0.4 rad/s) heading along its path (psi = w t + pi/2, r = w), the
    followers' references carrying its velocity and yaw rate (leader_feedforward = "measured"), with the
    predictor's tau a in u' ("derivative": the tuned preset's "rate" is in the test above)."""
    overrides = {**_CIRCLE, "formation.leader_feedforward": "measured",
                 "formation.acceleration_feedforward": "derivative"}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor)
    _compare_formation(fast, slow, TOL_SIM2_CIRCLE)
    np.testing.assert_allclose(fast.reference[:, 0, 8], 0.4 * fast.t + np.pi / 2, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "overrides, predictor, failure",
    [
        ({**_CIRCLE, "leader.angular_rate": -0.4, "formation.leader_feedforward": "measured",
          "formation.acceleration_feedforward": "none", "sim.duration": 12.0}, True, None),
        ({"leader.trajectory": "waypoints", "leader.yaw": "along_path", "formation.leader_feedforward": "reference",
          "formation.acceleration_feedforward": "rate", "sim.duration": 16.0,
          # a reversal (east, west), a climb without horizontal motion, north, south (reversal), north-east
          "leader.waypoints": [[0, 0, 0, 0], [3, 1, 0, 0], [6, -1, 0, 0], [8, -1, 0, 1], [10, -1, 1, 1],
                               [12, -1, -1, 1], [14, 0, 0, 1]]}, False, None),
        ({**_CIRCLE, "formation.leader_feedforward": "reference", "formation.acceleration_feedforward": "derivative",
          "sim.duration": 14.0}, True, 8.0),
    ],
    ids=["circle-cw-measured-none", "waypoints-reference-rate-no-predictor", "circle-reference-failure"],
)
def test_short_runs_with_the_new_choices_agree(overrides, predictor, failure):
    fast = quadform.run_formation("tuned", predictor=predictor, leader_failure_at=failure, overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor, leader_failure_at=failure)
    _compare_formation(fast, slow, TOL_SIM2_NEW_CHOICES)
    if failure is not None:
        assert slow["failure_step"] is not None and np.any(fast.leader != 0)


@pytest.mark.parametrize(
    "leader",
    [
        {"leader.velocity": [-0.3, 0.0, 0.1], "leader.psi_deg": 20.0},
        {"leader.velocity": [0.0, 0.0, 0.3], "leader.psi_deg": 20.0},  # no horizontal velocity: psi_deg alone
        {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": -0.7, "leader.psi_deg": 45.0},
        {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4, "leader.yaw": "constant",
         "leader.psi_deg": 33.0},
        # reversals (the short turn of +-pi is +pi), diagonal ones too, legs without horizontal motion (first,
        # middle), the hold after the last point
        {"leader.trajectory": "waypoints", "leader.psi_deg": -170.0,
         "leader.waypoints": [[0, 0, 0, 0], [1, 0, 0, 1], [2, 1, 0, 1], [3, 0, 0, 1], [4, 0, 1, 1], [5, 0, 0, 1],
                              [5.5, 0, 0, 2], [6, 1, 1, 2], [6.5, 0, 0, 2], [7, -1, 1, 2], [7.5, 0, 0, 2]]},
        {"leader.trajectory": "waypoints", "leader.waypoints": [[2, 0, 0, 0], [4, 0, 1, 0], [5, -1, 1, 0]]},
    ],
    ids=["ramp-west", "ramp-climb", "circle-cw", "circle-constant", "waypoints-reversals", "waypoints-late"],
)
def test_the_leaders_yaw_agrees_with_the_reference_trajectory(leader):
    """The leader (no delay) tracks its trajectory's yaw and yaw rate (section 5, "Leader trajectories")."""
    overrides = {"leader.yaw": "along_path", **leader, "sim.duration": 8.0}
    fast = quadform.run_formation("tuned", overrides=overrides)
    want = np.array([ref.leader_reference(fast.scenario["leader"], t)[[9, 10]] for t in fast.t])
    assert _max_diff("leader psi_ref", fast.reference[:, 0, 8], want[:, 0]) < TOL_LEADER_YAW
    assert _max_diff("leader r_ref", fast.reference[:, 0, 11], want[:, 1]) < TOL_LEADER_YAW


def _same_metrics(a, b, path="metrics"):
    """Nested dicts/lists equal, numbers to 1e-12 (relative above 1), None where the other has None."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same_metrics(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_metrics(x, y, f"{path}[{i}]")
    elif a is None or b is None or isinstance(a, (bool, str)):
        assert a == b, f"{path}: {a!r} != {b!r}"
    else:
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12), path


@pytest.mark.parametrize(
    "preset, failure, overrides",
    [
        ("tuned", None, {}),
        ("tuned", 20.0, {}),                                          # a new leader: a third pair, four intervals
        ("paper", None, {}),                                          # diverges at 27.2 s: the second interval ends there
        ("tuned", None, {"events.link_outages": [[3, 20.0, 22.0]]}),
        ("tuned", None, {"noise.position_std": 0.01, "link.loss_probability": 0.3, "link.jitter_max": 0.3}),
    ],
)
def test_formation_metrics_of_the_engine_agree_with_the_numpy_metrics(preset, failure, overrides):
    """The compiled engine's formation metrics against the NumPy ones computed from the run's own arrays."""
    from quadform.reference.metrics import formation_metrics

    r = quadform.run_formation(preset, leader_failure_at=failure, overrides=overrides)
    sc = r.core
    want = formation_metrics(r.t, r.separation, r.lam, r.lam_ref, r.leader, [iv.t0 for iv in sc.schedule],
                             [v.delay for v in sc.vehicles], sc.sim.duration, r.diverged_at, r.metrics["failed_at"])
    _same_metrics({k: r.metrics[k] for k in want}, want)
    assert len(r.metrics["pairs"]) == (3 if failure else 2)


# ---------------------------------------------------------------- formation.predictor = "smith" (section 5)

#: The Smith predictor at the gain the tuned preset flies it with (explicit, whatever the preset's default).
_SMITH = {"formation.predictor": "smith", "formation.k": [0.8] * 4}
#: Measured (50 s runs; the tuned preset's acceleration_feedforward "rate", leader_feedforward "reference" on
#: its ramp): at the paper's delays state 1.1e-13, reference 1.8e-14, control 5.5e-13, lam 1.5e-14; at 3x the
#: delays state 1.4e-13, reference 2.0e-14, control 5.3e-13, lam 1.3e-14; with the leader failing at 20 s state
#: 8.2e-14, reference 1.8e-14, control 3.7e-13, lam 7.1e-15.
TOL_SIM2_SMITH = {"state": 2e-12, "reference": 2e-13, "control": 1e-11, "lam": 2e-13}
#: The leader circling (radius 5 m, 0.4 rad/s, yaw constant) with "smith" and leader_feedforward "reference",
#: so that g_then (the trajectory at t_k + tau_i - tau_L) differs from g (50 s): state 9.0e-14, reference 1.3e-14,
#: control 2.2e-13, lam 9.8e-15.
TOL_SIM2_SMITH_CIRCLE = {"state": 1e-12, "reference": 2e-13, "control": 5e-12, "lam": 1e-13}


@pytest.mark.parametrize(
    "tau_scale, failure",
    [(1.0, None), (3.0, None), (1.0, 20.0)],
    ids=["paper-delays", "tau-x3", "leader-failure-20s"],
)
def test_simulation2_with_the_smith_predictor_agrees(tau_scale, failure):
    fast = quadform.run_formation("tuned", overrides=_SMITH, tau_scale=tau_scale, leader_failure_at=failure)
    assert fast.predictor == "smith" and fast.scenario["formation"]["predictor"] == "smith"
    slow = ref.simulate_formation(fast.scenario, leader_failure_at=failure)  # the scenario's predictor
    _compare_formation(fast, slow, TOL_SIM2_SMITH)
    if failure is not None:
        assert slow["failure_step"] is not None and np.any(fast.leader != 0)
    if tau_scale != 1.0:
        np.testing.assert_array_equal(slow["delay_steps"], [0, 45, 30])


def test_simulation2_with_the_smith_predictor_and_a_circling_leader_agrees():
    """"smith" with leader_feedforward = "reference" on a circle: the law's g_then is the leader's trajectory
    tau_i - tau_L ahead, not g (a reference using g there differs from the engine's references by 0.12 within
    the first second)."""
    overrides = {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4,
                 "leader.center": [-5.0, 0.0, 2.0], "formation.predictor": "smith",
                 "formation.leader_feedforward": "reference"}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, predictor=fast.predictor)
    _compare_formation(fast, slow, TOL_SIM2_SMITH_CIRCLE)


# ---------------------------------------------------------------- formation.period (section 5, "The ground station's
# own period"): the station at P = m h (slower) or h / m (faster), the vehicles, links and record at h = 0.01 s

#: Measured (max abs difference, each case; pytest -s prints them): P = 0.05 s, 50 s: state 3.8e-13, reference 5.5e-14,
#: control 5.5e-13, lam 2.5e-14; P = 0.005 s, 20 s: state 5.8e-14, reference 9.4e-15, control 2.1e-13, lam 5.3e-15;
#: P = 0.05 s with the leader failing at 20.02 s, 25 s: state 3.8e-13, reference 4.8e-14, control 2.9e-13, lam
#: 2.5e-14; P = 0.005 s with vehicle 3's link out 5-7 s, 9 s (the leash acts at both sub-steps): state 5.8e-14,
#: reference 7.3e-15, control 6.8e-14, lam 4.4e-15; P = 0.01 / 3 s with 1 cm of station noise, 10 s: state 4.2e-14,
#: reference 4.9e-15, control 4.6e-14, lam 6.2e-15 (with the three sub-steps' draws taken vehicle-major instead the
#: state differs by 0.21 within 3 s); P = 0.02 s, predictor "paper", acceleration_feedforward "derivative", 12 s:
#: state 1.6e-13, reference 2.5e-14, control 8.0e-14, lam 1.2e-14; P = h with station noise (the generator's check),
#: 3 s: state 2.0e-14, reference 6.5e-15, control 1.4e-14, lam 1.8e-15.
TOL_SIM2_PERIOD = {"state": 5e-12, "reference": 1e-12, "control": 1e-11, "lam": 5e-13}


class _EngineStationNoise:
    """The engine's generator of the ground station's ``[noise]``, for the reference's ``station_noise``: NOT part of
    the contract (docs/algorithm.md section 6: the station's noise "keeps its own generator", and the reference's is
    numpy's), reproduced here from the compiled engine (``formation/ground_station.hpp``, ``sim/formation_sim.hpp``)
    only so that a run with station noise can be compared bit for bit and the order of the draws be checked:
    ``std::mt19937_64`` seeded with ``derive_seed(sim.seed, 0)`` (section 6's function), normals from libstdc++'s
    ``std::normal_distribution`` (Marsaglia's polar method on ``generate_canonical<double, 53>``, the second normal
    of each pair kept for the next draw).  Another standard library's normal_distribution draws other numbers."""

    _MASK = (1 << 64) - 1

    def __init__(self, sim_seed, key=None):
        """The station's generator of a run with ``sim.seed = sim_seed`` (``key``: seed the mt19937_64 with it)."""
        from quadform.reference.rng import derive_seed

        mt = [(derive_seed(int(sim_seed), 0) if key is None else int(key)) & self._MASK]
        for i in range(1, 312):
            mt.append((6364136223846793005 * (mt[-1] ^ (mt[-1] >> 62)) + i) & self._MASK)
        self._mt, self._index, self._saved = mt, 312, None

    def _next(self):
        mt = self._mt
        if self._index >= 312:  # the twist
            for i in range(312):
                x = (mt[i] & 0xFFFFFFFF80000000) | (mt[(i + 1) % 312] & 0x7FFFFFFF)
                mt[i] = mt[(i + 156) % 312] ^ (x >> 1) ^ (0xB5026F5AA96619E9 if x & 1 else 0)
            self._index = 0
        y = mt[self._index]
        self._index += 1
        y ^= (y >> 29) & 0x5555555555555555
        y ^= (y << 17) & 0x71D67FFFEDA60000
        y ^= (y << 37) & 0xFFF7EEE000000000
        return (y ^ (y >> 43)) & self._MASK

    def _uniform(self):
        import math

        u = float(self._next()) / 18446744073709551616.0
        return u if u < 1.0 else math.nextafter(1.0, 0.0)

    def _normal(self):
        import math

        if self._saved is not None:
            out, self._saved = self._saved, None
            return out
        while True:
            x, y = 2.0 * self._uniform() - 1.0, 2.0 * self._uniform() - 1.0
            r2 = x * x + y * y
            if not (r2 > 1.0 or r2 == 0.0):
                break
        mult = math.sqrt(-2.0 * math.log(r2) / r2)
        self._saved = x * mult
        return y * mult

    def standard_normal(self, shape):
        return np.array([self._normal() for _ in range(int(np.prod(shape)))]).reshape(shape)


def test_the_engines_station_noise_generator_is_reproduced():
    """The replica above: std::mt19937_64's 10000th output of the default seed (the standard's check value), and a
    P = h run with 1 cm of station noise bit for bit (to round-off), so that the sub-step case below tests the order
    of the draws and not the generator."""
    g = _EngineStationNoise(0, key=5489)
    for _ in range(9999):
        g._next()
    assert g._next() == 9981545732273789042
    overrides = {"noise.position_std": 0.01, "sim.duration": 3.0}
    fast = quadform.run_formation("tuned", overrides=overrides)
    slow = ref.simulate_formation(fast.scenario, station_noise=_EngineStationNoise(0))
    _compare_formation(fast, slow, TOL_SIM2_PERIOD)


@pytest.mark.parametrize(
    "overrides, failure",
    [
        ({"formation.period": 0.05}, None),
        ({"formation.period": 0.005, "sim.duration": 20.0}, None),
        ({"formation.period": 0.05, "sim.duration": 25.0}, 20.02),
        ({"formation.period": 0.005, "sim.duration": 9.0, "events.link_outages": [[3, 5.0, 7.0]]}, None),
        ({"formation.period": 0.01 / 3, "noise.position_std": 0.01, "sim.duration": 10.0}, None),
        ({"formation.period": 0.02, "formation.predictor": "paper", "formation.acceleration_feedforward": "derivative",
          "sim.duration": 12.0}, None),
    ],
    ids=["slower-x5", "faster-x2", "slower-x5-leader-failure", "faster-x2-outage-leash", "faster-x3-noise",
         "slower-x2-paper-derivative"],
)
def test_simulation2_with_the_ground_stations_own_period_agrees(overrides, failure):
    fast = quadform.run_formation("tuned", leader_failure_at=failure, overrides=overrides)
    assert fast.scenario["formation"]["period"] == overrides["formation.period"]
    noise = _EngineStationNoise(fast.scenario["sim"]["seed"]) if "noise.position_std" in overrides else None
    slow = ref.simulate_formation(fast.scenario, leader_failure_at=failure, station_noise=noise)
    assert slow["station_period"] == overrides["formation.period"]
    _compare_formation(fast, slow, TOL_SIM2_PERIOD)
    if "events.link_outages" in overrides:
        np.testing.assert_array_equal(fast.failsafe, slow["failsafe"])
    if failure is not None:
        # the leader holds from the first vehicle step at or after 20.02 s; the station (every 0.05 s) hands over
        # at its first step at or after it, 20.05 s: the leader rows switch there
        assert slow["failure_step"] == 2002 and slow["handover_step"] == 2005
        assert fast.metrics["failed_at"] == pytest.approx(slow["failure_step"] * 0.01, abs=1e-12)
        assert fast.failed_leader == 1 and fast.new_leader == 2
        np.testing.assert_array_equal(np.flatnonzero(np.diff(fast.leader)), [2004])


# ---------------------------------------------------------------- the leader in a turning frame (section 5): eq 13 and
# g_then at the leader's yaw when the command acts (psi_L + tau_i r_L, "smith" with leader_feedforward "reference"),
# and formation.leader_yaw_rate_max_deg (the leader's packet yaw turning at most r_max P per station step)

#: Measured (max abs difference, each case; pytest -s prints them): the circle along its path, 20 s: state 2.9e-13,
#: reference 2.9e-14, control 1.7e-13, lam 3.1e-14; with the limit 30 deg/s (the leader, from 10 deg, meets its path's
#: heading at 11.3 s), 20 s: state 1.3e-13, reference 1.8e-14, control 2.1e-13, lam 1.5e-14; starting along its path
#: (90 deg) with the limit 45 deg/s (never reached: the path turns at 23 deg/s), 20 s: state 2.6e-13, reference
#: 3.0e-14, control 1.4e-13, lam 2.4e-14; the limit 30 deg/s with P = 0.02 s, 12 s: state 8.9e-14, reference 1.5e-14,
#: control 9.6e-14, lam 8.9e-15; the limit 30 deg/s and the leader failing at 8 s, 14 s: state 1.3e-13, reference
#: 2.0e-14, control 1.0e-13, lam 1.6e-14; the leader's link delayed 0.1 s (tau_i - tau_L: 0.05 s for vehicle 2, 0 for
#: vehicle 3, converted at psi_L), 12 s: state 3.0e-14, reference 2.9e-14, control 9.6e-14, lam 2.8e-14.  A reference
#: converting at psi_L (the paper's eq 13) differs by 6.2 in state, one with g_then at the measured yaw by 2.4, one
#: limiting the new leader against its integrated reference (not its last packet yaw) by 0.10, one with the limit
#: r_max h instead of r_max P by 13.5, one with g_then's yaw ahead by tau_i - tau_L (not tau_i) by 0.80.
TOL_SIM2_LEADER_YAW = {"state": 5e-12, "reference": 5e-13, "control": 5e-12, "lam": 5e-13}

#: The tuned preset ("smith", leader_feedforward "reference") with the leader circling along its path.
_CIRCLE_ALONG = {"leader.trajectory": "circle", "leader.radius": 5.0, "leader.angular_rate": 0.4,
                 "leader.center": [-5.0, 0.0, 2.0], "leader.yaw": "along_path"}


@pytest.mark.parametrize(
    "overrides, failure",
    [
        ({**_CIRCLE_ALONG, "sim.duration": 20.0}, None),
        ({**_CIRCLE_ALONG, "formation.leader_yaw_rate_max_deg": 30.0, "sim.duration": 20.0}, None),
        ({**_CIRCLE_ALONG, "vehicles.0.psi_deg": 90.0, "formation.leader_yaw_rate_max_deg": 45.0,
          "sim.duration": 20.0}, None),
        ({**_CIRCLE_ALONG, "formation.leader_yaw_rate_max_deg": 30.0, "formation.period": 0.02, "sim.duration": 12.0},
         None),
        ({**_CIRCLE_ALONG, "formation.leader_yaw_rate_max_deg": 30.0, "sim.duration": 14.0}, 8.0),
        ({**_CIRCLE_ALONG, "vehicles.0.delay": 0.1, "sim.duration": 12.0}, None),
    ],
    ids=["circle-along-path", "circle-along-path-limit-30", "circle-along-path-from-90-limit-45",
         "circle-along-path-limit-30-period-0.02", "circle-along-path-limit-30-leader-failure-8s",
         "circle-along-path-leader-delay-0.1"],
)
def test_simulation2_with_the_leader_turning_agrees(overrides, failure):
    """The tuned preset ("smith", leader_feedforward "reference") with the leader circling along its path: eq 13 and
    g_then at psi_L + tau_i r_L when tau_i - tau_L > 0, and the leader's packet yaw limited to r_max P per station
    step (formation.leader_yaw_rate_max_deg; after the failure the new leader's, against its last packet yaw)."""
    fast = quadform.run_formation("tuned", leader_failure_at=failure, overrides=overrides)
    assert fast.predictor == "smith" and fast.scenario["formation"]["leader_feedforward"] == "reference"
    slow = ref.simulate_formation(fast.scenario, leader_failure_at=failure)
    _compare_formation(fast, slow, TOL_SIM2_LEADER_YAW)
    if failure is not None:
        assert slow["failure_step"] == 800 and np.any(fast.leader != 0)


@pytest.mark.parametrize(
    "field, value, accepted",
    [
        ("formation.leader_yaw_rate_max_deg", 0.0, False),
        ("formation.leader_yaw_rate_max_deg", -30.0, False),
        ("formation.leader_yaw_rate_max_deg", 30.0, True),
        ("formation.period", 0.01 / 100, True),   # h / m up to m = 100
        ("formation.period", 0.01 / 101, False),
        ("formation.period", 0.01 * 5, True),     # m h
    ],
)
def test_the_engine_and_the_reference_refuse_the_same_new_fields(field, value, accepted):
    """The engine's validation and the reference's, on the two fields' new ranges (refusals name the field)."""
    overrides = {field: value, "sim.duration": 0.02}
    if accepted:
        fast = quadform.run_formation("tuned", overrides=overrides)
        ref.formation_params(fast.scenario)
        return
    with pytest.raises(Exception, match=field.replace(".", r"\.")):
        quadform.run_formation("tuned", overrides=overrides)
    scenario = quadform.run_formation("tuned", overrides={"sim.duration": 0.02}).scenario
    section, key = field.split(".")
    scenario[section][key] = value
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        ref.formation_params(scenario)
