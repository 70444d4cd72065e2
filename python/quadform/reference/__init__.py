"""Independent NumPy reference implementation of the quadform algorithm.

Written from the paper (Du, Pu, Yi) and docs/algorithm.md only, to cross-check the compiled
library on whole runs.  Pure Python + NumPy; it does not import the compiled ``_core``.

Modules, by the blocks of the contract:

* :mod:`.adrc` -- fal, fhan, TD, ESOs (section 1);  :mod:`.plant` -- eq 5, eq 6 (section 2);
* :mod:`.tracking` -- the tracking controller and Simulation 1 (sections 3, 4), with the dispatch on
  ``control.kind`` (section 7); :mod:`.gate` -- the measurement gate and the validity of a step (section 3),
  which every kind goes through; :mod:`.ladrc` and :mod:`.pid` -- the baseline controllers (section 7);
  :mod:`.control_steps` -- the steps of section 3 every kind shares;
* :mod:`.formation` -- relative motion, the pair controller, the link, trajectories, schedule, leader
  failure, and the Simulation-2 loop (section 5); :mod:`.ground_station` -- the station's side;
  :mod:`.receiver` -- the vehicle's side of the link; :mod:`.vehicle` -- one vehicle (true plant, sensors,
  onboard controller, receiver), flown by both simulations;
* the world the controller does not know (section 6): :mod:`.rng` (portable SplitMix64 streams),
  :mod:`.truth` (true parameters, motors, drag, gust phase, the true plant), :mod:`.rigid_body`
  (quaternion Newton-Euler), :mod:`.wind` (constant and Dryden wind), :mod:`.sensors`;
* :mod:`.metrics` -- formation metrics, ground violation, collisions.
"""

from .adrc import (
    eso2_step,
    eso3_step,
    eso_error_matrix_2,
    eso_error_matrix_3,
    eso_spectral_radius_2,
    eso_spectral_radius_3,
    fal,
    fhan,
    fhan_fsg,
    fsg,
    td_step,
    wrap_angle,
)
from .formation import (
    LINK_CAPACITY,
    link_down,
    Link,
    LossModel,
    check_formation_stability,
    follower_input,
    formation_f,
    formation_f_as_printed,
    formation_params,
    leader_reference,
    gilbert_elliott_probabilities,
    link_delay_steps,
    link_rng,
    loss_pattern,
    pair_params,
    pair_reset,
    pair_step,
    relative_rate,
    relative_state,
    remap_offsets,
    schedule_index,
    schedule_table,
    select_new_leader,
    simulate_formation,
    to_earth_frame,
    to_leader_frame,
)
from .gate import (
    GATE_DEFAULTS,
    gate_params,
    gate_prediction,
    gate_reset,
    gate_step,
    gate_thresholds,
    reinitialise,
    safe_output,
)
from .ground_station import GroundStation
from .ladrc import check_ladrc_stability, ladrc_betas, ladrc_params, ladrc_reset, ladrc_step
from .metrics import collision_count, formation_metrics, ground_violation_at, min_separation
from .pid import pid_params, pid_reset, pid_step
from .plant import (
    clamped_squared_speeds,
    gust,
    hover_rotor_speed,
    mix,
    mixing_matrix,
    plant_derivative,
    plant_params,
    rk4_step,
    unmix,
    unmix_clamped,
)
from .receiver import Receiver, hold_reference
from .rigid_body import (
    body_to_euler_rates,
    euler_rates_to_body,
    euler_rotation_matrix,
    euler_to_quaternion,
    normalise_quaternion,
    quaternion_multiply,
    quaternion_rotation_matrix,
    quaternion_to_euler,
    rigid_body_derivative,
    state12_to_13,
    state13_to_12,
)
from .rng import GUST, SENSORS, TRUTH, WIND, Stream, derive_seed, mix64, splitmix64_outputs, vehicle_stream, vehicle_stream_key
from .sensors import Sensors, sensor_params, sensor_std
from .tracking import (
    CONTROLLER_KINDS,
    FEEDFORWARD_SIZE,
    adrc_reset,
    adrc_step,
    check_observer_stability,
    controller_reset,
    controller_step,
    is_diverged,
    load_scenario,
    recorded_rows,
    simulate_tracking,
    tracking_params,
)
from .truth import (
    Motors,
    TruePlant,
    draw_truth,
    drag_acceleration,
    gust_phase,
    is_default_truth,
    motor_speed,
    truth_params,
    vehicle_gust,
    world_params,
)
from .vehicle import Vehicle
from .wind import Wind, dryden_parameters, dryden_stationary, wind_params

__all__ = [
    "fal",
    "fhan",
    "fsg",
    "fhan_fsg",
    "wrap_angle",
    "td_step",
    "eso2_step",
    "eso3_step",
    "eso_error_matrix_2",
    "eso_error_matrix_3",
    "eso_spectral_radius_2",
    "eso_spectral_radius_3",
    "plant_params",
    "mixing_matrix",
    "mix",
    "unmix",
    "unmix_clamped",
    "hover_rotor_speed",
    "gust",
    "plant_derivative",
    "rk4_step",
    "load_scenario",
    "tracking_params",
    "check_observer_stability",
    "controller_reset",
    "controller_step",
    "is_diverged",
    "recorded_rows",
    "simulate_tracking",
    # section 3, step 0 and "Validity": the measurement gate, the safe command
    "GATE_DEFAULTS",
    "gate_params",
    "gate_thresholds",
    "gate_reset",
    "gate_prediction",
    "gate_step",
    "reinitialise",
    "safe_output",
    "FEEDFORWARD_SIZE",
    # section 7: the baseline controllers
    "CONTROLLER_KINDS",
    "adrc_reset",
    "adrc_step",
    "ladrc_params",
    "ladrc_betas",
    "check_ladrc_stability",
    "ladrc_reset",
    "ladrc_step",
    "pid_params",
    "pid_reset",
    "pid_step",
    "relative_state",
    "relative_rate",
    "formation_f",
    "formation_f_as_printed",
    "follower_input",
    "to_leader_frame",
    "to_earth_frame",
    "pair_params",
    "check_formation_stability",
    "pair_reset",
    "pair_step",
    "link_delay_steps",
    "Link",
    "LINK_CAPACITY",
    "LossModel",
    "loss_pattern",
    "gilbert_elliott_probabilities",
    "link_rng",
    "leader_reference",
    "schedule_index",
    "schedule_table",
    "select_new_leader",
    "remap_offsets",
    "formation_params",
    "simulate_formation",
    "link_down",
    "clamped_squared_speeds",
    # blocks of Simulation 2
    "GroundStation",
    "Receiver",
    "hold_reference",
    "Vehicle",
    # metrics
    "formation_metrics",
    "ground_violation_at",
    "min_separation",
    "collision_count",
    # section 6: random numbers
    "TRUTH",
    "GUST",
    "WIND",
    "SENSORS",
    "mix64",
    "derive_seed",
    "splitmix64_outputs",
    "Stream",
    "vehicle_stream_key",
    "vehicle_stream",
    # section 6: the true vehicle
    "truth_params",
    "is_default_truth",
    "world_params",
    "draw_truth",
    "gust_phase",
    "vehicle_gust",
    "motor_speed",
    "Motors",
    "drag_acceleration",
    "TruePlant",
    # section 6: rigid body
    "euler_rotation_matrix",
    "quaternion_rotation_matrix",
    "quaternion_multiply",
    "euler_to_quaternion",
    "quaternion_to_euler",
    "euler_rates_to_body",
    "body_to_euler_rates",
    "state12_to_13",
    "state13_to_12",
    "normalise_quaternion",
    "rigid_body_derivative",
    # section 6: wind and sensors
    "wind_params",
    "dryden_parameters",
    "dryden_stationary",
    "Wind",
    "sensor_params",
    "sensor_std",
    "Sensors",
]
