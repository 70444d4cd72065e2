"""(b) One vehicle's control period: quadform's compiled loop against RotorPy's ``SE3Control`` + ``Multirotor``
stepped from Python (:func:`bench_step`, :func:`bench_rotorpy`)."""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from .cpp import _google_benchmark
from .timing import _median, _rotorpy_version


def bench_rotorpy(periods: int) -> dict[str, Any]:
    """RotorPy's SE3Control + Multirotor (crazyflie parameters, its defaults: aerodynamics on, RK45 through
    scipy's solve_ivp), stepped as rotorpy.simulate does: per 10 ms period the wind (none) is set, one
    vehicle.step(state, control, t_step) and one controller.update(t, state, flat). From rest at the origin
    to a hover setpoint at (0.5, 0.3, 0.3) m."""
    h = 0.01
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from rotorpy.controllers.quadrotor_control import SE3Control
            from rotorpy.trajectories.hover_traj import HoverTraj
            from rotorpy.vehicles.crazyflie_params import quad_params
            from rotorpy.vehicles.multirotor import Multirotor

            vehicle = Multirotor(quad_params)
            controller = SE3Control(quad_params)
            trajectory = HoverTraj(x0=np.array([0.5, 0.3, 0.3]))
            state = {k: np.array(v, dtype=float) for k, v in vehicle.initial_state.items()}
            t = 0.0
            control = controller.update(t, state, trajectory.update(t))
            warm = 5
            t0 = 0.0
            for k in range(warm + periods):
                if k == warm:
                    t0 = time.perf_counter()
                t += h
                state["wind"] = np.zeros(3)
                state = vehicle.step(state, control, h)
                control = controller.update(t, state, trajectory.update(t))
            elapsed = time.perf_counter() - t0
    except ImportError as exc:
        return {"available": False, "note": f"rotorpy not importable ({exc}); pip install rotorpy"}
    except Exception as exc:  # a RotorPy version with another API: the row says so, the run goes on
        return {"available": False, "note": f"rotorpy failed: {type(exc).__name__}: {exc}"}
    return {
        "available": True,
        "version": _rotorpy_version(),
        "periods": periods,
        "per_step_s": elapsed / periods,
        "final_position": [float(x) for x in state["x"]],
        "note": "crazyflie (27 g) with SE3Control, RK45; quadform's vehicle is Table 1's (1 kg) with ADRC",
    }


def bench_step(quick: bool, cpp: dict[str, Any]) -> dict[str, Any]:
    from quadform import _core, api

    scenario, _ = api.tracking_scenario("paper")
    steps = int(round(scenario.sim.duration / scenario.sim.control_period))
    t_sim1 = _median(lambda: _core.simulate_tracking(scenario), 3 if quick else 30)
    per_loop = t_sim1 / steps
    per_gb = _google_benchmark(cpp, "BM_ClosedLoopPerVehicle")
    per_truth = _google_benchmark(cpp, "BM_ClosedLoopPerVehicleTruthWorld")
    rp = bench_rotorpy(10 if quick else 300)
    out = {
        "sim1_steps": steps,
        "sim1_compiled_s": t_sim1,
        "quadform_sim1_loop_per_step_s": per_loop,
        "quadform_google_benchmark_per_step_s": per_gb,
        "rotorpy": rp,
        "rotorpy_vs_sim1_loop": None,
        "rotorpy_vs_google_benchmark": None,
        "quadform_truth_world_google_benchmark_per_step_s": per_truth,
        "rotorpy_vs_truth_world": None,
    }
    if rp.get("available"):
        out["rotorpy_vs_sim1_loop"] = rp["per_step_s"] / per_loop
        if per_gb:
            out["rotorpy_vs_google_benchmark"] = rp["per_step_s"] / per_gb
        if per_truth:  # RotorPy's Multirotor models its motors and drag by default: like against like
            out["rotorpy_vs_truth_world"] = rp["per_step_s"] / per_truth
    return out
