"""Independent NumPy reference implementation of the quadform algorithm.

Written from the paper (Du, Pu, Yi) and docs/algorithm.md only, to cross-check the compiled
library on whole runs.  Pure Python + NumPy; it does not import the compiled ``_core``.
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
from .plant import (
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
from .tracking import (
    check_observer_stability,
    controller_reset,
    controller_step,
    is_diverged,
    load_scenario,
    simulate_tracking,
    tracking_params,
)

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
    "simulate_tracking",
]
