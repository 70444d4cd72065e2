"""
quadform's compiled core: ADRC blocks, plant, tracking controller and simulations (double precision).
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['Eso2', 'Eso2Params', 'Eso3', 'Eso3Params', 'EventParams', 'FormationInterval', 'FormationParams', 'FormationScenario', 'GateParams', 'GustParams', 'InitialState', 'InnerLoopParams', 'LadrcParams', 'LeaderTrajectory', 'LinkParams', 'Mixer', 'NoiseParams', 'OuterLoopParams', 'PairController', 'PairControllerParams', 'PidParams', 'Quadrotor', 'QuadrotorParams', 'RunError', 'SensorParams', 'SimParams', 'StepReference', 'TdParams', 'TdSetParams', 'TrackingController', 'TrackingControllerParams', 'TrackingDifferentiator', 'TrackingOutput', 'TrackingScenario', 'TrackingSetpoint', 'TruthParams', 'VehicleConfig', 'WindParams', 'fal', 'fhan', 'follower_input', 'formation_f', 'formation_preset', 'grid_formation', 'relative_rate', 'relative_state', 'simulate_formation', 'simulate_formation_batch', 'simulate_tracking', 'simulate_tracking_batch', 'to_earth_frame', 'tracking_preset', 'validate_batch', 'vehicle_stream_normals', 'vehicle_stream_uniforms']
class RunError(RuntimeError):
    pass
class TdParams:
    """
    Parameters of a tracking differentiator (eq 11).
    """
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, r: typing.SupportsFloat | typing.SupportsIndex, h0: typing.SupportsFloat | typing.SupportsIndex, h: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    def validate(self) -> typing.Any:
        """
        None if valid, else (field, message).
        """
    @property
    def h(self) -> float:
        """
        [s] sample period, (0, inf).
        """
    @h.setter
    def h(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def h0(self) -> float:
        """
        [s] filter factor, [h, inf).
        """
    @h0.setter
    def h0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def r(self) -> float:
        """
        Speed factor, (0, inf).
        """
    @r.setter
    def r(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class TrackingDifferentiator:
    """
    Tracking differentiator of eq 11.
    
    Parameters
    ----------
    params : TdParams
        Validated; a bad field raises ValueError naming it.
    wrap_error : bool
        Wrap ``x1 - v`` to (-pi, pi] (for yaw).
    """
    def __init__(self, params: TdParams, wrap_error: bool = False) -> None:
        ...
    def reset(self, x1: typing.SupportsFloat | typing.SupportsIndex, x2: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def step(self, v: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        One sample with input v; False (state unchanged) if v is not finite.
        """
    @property
    def acceleration(self) -> float:
        ...
    @property
    def x1(self) -> float:
        ...
    @property
    def x2(self) -> float:
        ...
class Eso2Params:
    """
    Parameters of the 2nd-order ESO (eq 8, 23).
    """
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, beta1: typing.SupportsFloat | typing.SupportsIndex, beta2: typing.SupportsFloat | typing.SupportsIndex, alpha: typing.SupportsFloat | typing.SupportsIndex, delta: typing.SupportsFloat | typing.SupportsIndex, h: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    def linearised_error_matrix(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        ...
    def spectral_radius(self) -> float:
        """
        Spectral radius of the linearised discrete error dynamics; < 1 is stable.
        """
    def validate(self) -> typing.Any:
        ...
    @property
    def alpha(self) -> float:
        ...
    @alpha.setter
    def alpha(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta1(self) -> float:
        ...
    @beta1.setter
    def beta1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta2(self) -> float:
        ...
    @beta2.setter
    def beta2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def delta(self) -> float:
        ...
    @delta.setter
    def delta(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def h(self) -> float:
        ...
    @h.setter
    def h(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Eso2:
    """
    Second-order ESO (eq 8, 23 with erratum 2). Raises ValueError if unstable.
    """
    def __init__(self, params: Eso2Params) -> None:
        ...
    def reset(self, z1: typing.SupportsFloat | typing.SupportsIndex, z2: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def step(self, y: typing.SupportsFloat | typing.SupportsIndex, b: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        One sample: measurement y, known input term b. False (state unchanged) if not finite.
        """
    @property
    def z1(self) -> float:
        ...
    @property
    def z2(self) -> float:
        ...
class Eso3Params:
    """
    Parameters of the 3rd-order ESO (eq 27).
    """
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, beta1: typing.SupportsFloat | typing.SupportsIndex, beta2: typing.SupportsFloat | typing.SupportsIndex, beta3: typing.SupportsFloat | typing.SupportsIndex, alpha1: typing.SupportsFloat | typing.SupportsIndex, alpha2: typing.SupportsFloat | typing.SupportsIndex, delta: typing.SupportsFloat | typing.SupportsIndex, h: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    def linearised_error_matrix(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        ...
    def spectral_radius(self) -> float:
        ...
    def validate(self) -> typing.Any:
        ...
    @property
    def alpha1(self) -> float:
        ...
    @alpha1.setter
    def alpha1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def alpha2(self) -> float:
        ...
    @alpha2.setter
    def alpha2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta1(self) -> float:
        ...
    @beta1.setter
    def beta1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta2(self) -> float:
        ...
    @beta2.setter
    def beta2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta3(self) -> float:
        ...
    @beta3.setter
    def beta3(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def delta(self) -> float:
        ...
    @delta.setter
    def delta(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def h(self) -> float:
        ...
    @h.setter
    def h(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Eso3:
    """
    Third-order ESO (eq 27). Raises ValueError if unstable.
    """
    def __init__(self, params: Eso3Params) -> None:
        ...
    def reset(self, z1: typing.SupportsFloat | typing.SupportsIndex, z2: typing.SupportsFloat | typing.SupportsIndex = 0.0, z3: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def step(self, y: typing.SupportsFloat | typing.SupportsIndex, b: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        ...
    @property
    def z1(self) -> float:
        ...
    @property
    def z2(self) -> float:
        ...
    @property
    def z3(self) -> float:
        ...
class QuadrotorParams:
    """
    Physical parameters (Table 1); the scenario section `plant`.
    """
    def __init__(self) -> None:
        ...
    def hover_rotor_speed(self) -> float:
        """
        sqrt(m g / (4 k_T)) [rad/s].
        """
    def validate(self) -> typing.Any:
        ...
    @property
    def arm_length(self) -> float:
        """
        [m] (0, inf)
        """
    @arm_length.setter
    def arm_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drag_torque_coefficient(self) -> float:
        """
        [N m s^2] k_d, (0, inf)
        """
    @drag_torque_coefficient.setter
    def drag_torque_coefficient(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gravity(self) -> float:
        """
        [m/s^2] (0, inf)
        """
    @gravity.setter
    def gravity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def inertia_x(self) -> float:
        """
        [kg m^2] (0, inf)
        """
    @inertia_x.setter
    def inertia_x(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def inertia_y(self) -> float:
        """
        [kg m^2] (0, inf)
        """
    @inertia_y.setter
    def inertia_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def inertia_z(self) -> float:
        """
        [kg m^2] (0, inf)
        """
    @inertia_z.setter
    def inertia_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mass(self) -> float:
        """
        [kg] (0, inf)
        """
    @mass.setter
    def mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rotor_speed_max(self) -> float:
        """
        [rad/s] (rotor_speed_min, inf)
        """
    @rotor_speed_max.setter
    def rotor_speed_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rotor_speed_min(self) -> float:
        """
        [rad/s] [0, rotor_speed_max)
        """
    @rotor_speed_min.setter
    def rotor_speed_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def thrust_coefficient(self) -> float:
        """
        [N s^2] k_T (Table 1's k_r), (0, inf)
        """
    @thrust_coefficient.setter
    def thrust_coefficient(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class GustParams:
    """
    Gusts (a_x, a_y, a_z) sign(sin(omega t)); section `disturbance`.
    """
    def __call__(self, t: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        The acceleration disturbance at time t.
        """
    def __init__(self) -> None:
        ...
    def validate(self) -> typing.Any:
        ...
    @property
    def gust_frequency(self) -> float:
        """
        [rad/s] [0, inf)
        """
    @gust_frequency.setter
    def gust_frequency(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gust_x(self) -> float:
        """
        [m/s^2] finite
        """
    @gust_x.setter
    def gust_x(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gust_y(self) -> float:
        """
        [m/s^2] finite
        """
    @gust_y.setter
    def gust_y(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gust_z(self) -> float:
        """
        [m/s^2] finite
        """
    @gust_z.setter
    def gust_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def independent(self) -> bool:
        """
        true: each vehicle its own seeded phase of the square wave; false: every vehicle the same gust
        """
    @independent.setter
    def independent(self, arg0: bool) -> None:
        ...
class TruthParams:
    """
    Section `truth`: how each real vehicle differs from the nominal `plant`.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> typing.Any:
        ...
    @property
    def arm_length_scale(self) -> float:
        """
        true / nominal l, (0, 100]
        """
    @arm_length_scale.setter
    def arm_length_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drag(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [N s^2/m^2] body-frame quadratic drag c_x, c_y, c_z, each [0, 100]
        """
    @drag.setter
    def drag(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def drag_torque_coefficient_scale(self) -> float:
        """
        true / nominal k_d, (0, 100]
        """
    @drag_torque_coefficient_scale.setter
    def drag_torque_coefficient_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dynamics(self) -> str:
        """
        "paper" (eq 5) | "rigid_body" (Newton-Euler, quaternion)
        """
    @dynamics.setter
    def dynamics(self, arg0: str) -> None:
        ...
    @property
    def inertia_scale(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        true / nominal J_x, J_y, J_z, each (0, 100]
        """
    @inertia_scale.setter
    def inertia_scale(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def mass_scale(self) -> float:
        """
        true / nominal mass, (0, 100]
        """
    @mass_scale.setter
    def mass_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def motor_time_constant(self) -> float:
        """
        [s] first-order rotor lag, [0, 1]
        """
    @motor_time_constant.setter
    def motor_time_constant(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def spread(self) -> float:
        """
        each vehicle's factors uniform within +-spread (relative), [0, 1)
        """
    @spread.setter
    def spread(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def thrust_coefficient_scale(self) -> float:
        """
        true / nominal k_T, (0, 100]
        """
    @thrust_coefficient_scale.setter
    def thrust_coefficient_scale(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class WindParams:
    """
    Section `wind`: none, constant, or Dryden (MIL-F-8785C) turbulence on a mean.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> typing.Any:
        ...
    @property
    def altitude(self) -> float:
        """
        [m] of the Dryden scales, [3.048, 304.8]
        """
    @altitude.setter
    def altitude(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mean(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m/s] earth frame, each [-100, 100]
        """
    @mean.setter
    def mean(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def model(self) -> str:
        """
        "none" | "constant" | "dryden"
        """
    @model.setter
    def model(self, arg0: str) -> None:
        ...
    @property
    def turbulence(self) -> float:
        """
        [m/s] sigma_w = 0.1 W_20 (light 0.77, moderate 1.54), [0, 10]
        """
    @turbulence.setter
    def turbulence(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class SensorParams:
    """
    Section `sensors`: white onboard measurement noise, seeded by sim.seed.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> typing.Any:
        ...
    @property
    def attitude_std_deg(self) -> float:
        """
        [deg] [0, 100]
        """
    @attitude_std_deg.setter
    def attitude_std_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def position_std(self) -> float:
        """
        [m] [0, 100]
        """
    @position_std.setter
    def position_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_std_deg(self) -> float:
        """
        [deg/s] [0, 100]
        """
    @rate_std_deg.setter
    def rate_std_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def velocity_std(self) -> float:
        """
        [m/s] [0, 100]
        """
    @velocity_std.setter
    def velocity_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Mixer:
    """
    Rotor mixing of eq 6 (erratum 1) and its clamped inverse.
    """
    def __init__(self, params: QuadrotorParams) -> None:
        ...
    def rotor_speeds(self, wrench: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"], bool]:
        """
        Inverse of eq 6 with the rotor limits: (rotor speeds, saturated).
        """
    def wrench(self, rotor_speed: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        (F, tau_phi, tau_theta, tau_psi) of eq 6.
        """
    @property
    def matrix(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        ...
class Quadrotor:
    """
    The 12-state model of eq 5.
    """
    def __init__(self, params: QuadrotorParams) -> None:
        ...
    def derivative(self, state: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"], wrench: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"], disturbance: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"] = ...) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 1]"]:
        """
        Eq 5: the state derivative for wrench (F, tau) and acceleration disturbance d.
        """
    def integrate(self, state: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"], rotor_speed: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"], t: typing.SupportsFloat | typing.SupportsIndex, period: typing.SupportsFloat | typing.SupportsIndex, substeps: typing.SupportsInt | typing.SupportsIndex = 1, gust: GustParams | None = None) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 1]"]:
        """
        RK4 over one period with the rotor speeds held; returns the new state. gust: None, no gust.
        """
class TdSetParams:
    """
    The TDs of Table 1 (section `control.td`).
    """
    def __init__(self) -> None:
        ...
    @property
    def h0(self) -> float:
        """
        [s] filter factor, [control period, inf)
        """
    @h0.setter
    def h0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def r_omega(self) -> float:
        """
        attitude-rate references, (0, inf)
        """
    @r_omega.setter
    def r_omega(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def r_xi(self) -> float:
        """
        [rad/s^2] attitude-angle references, (0, inf)
        """
    @r_xi.setter
    def r_xi(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def r_xy(self) -> float:
        """
        [m/s^2] x, y position references, (0, inf)
        """
    @r_xy.setter
    def r_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def r_z(self) -> float:
        """
        [m/s^2] z position reference, (0, inf)
        """
    @r_z.setter
    def r_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class OuterLoopParams:
    """
    DI outer loop and its ESOs (section `control.outer`, eq 23-24).
    """
    def __init__(self) -> None:
        ...
    @property
    def alpha(self) -> float:
        ...
    @alpha.setter
    def alpha(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta_01(self) -> float:
        ...
    @beta_01.setter
    def beta_01(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta_02(self) -> float:
        ...
    @beta_02.setter
    def beta_02(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def delta(self) -> float:
        ...
    @delta.setter
    def delta(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_x1(self) -> float:
        ...
    @k_x1.setter
    def k_x1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_x2(self) -> float:
        ...
    @k_x2.setter
    def k_x2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_y1(self) -> float:
        ...
    @k_y1.setter
    def k_y1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_y2(self) -> float:
        ...
    @k_y2.setter
    def k_y2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class InnerLoopParams:
    """
    Back-stepping inner loop and its ESOs (section `control.inner`, eq 27-31).
    """
    def __init__(self) -> None:
        ...
    @property
    def alpha_1(self) -> float:
        ...
    @alpha_1.setter
    def alpha_1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def alpha_2(self) -> float:
        ...
    @alpha_2.setter
    def alpha_2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta_1(self) -> float:
        ...
    @beta_1.setter
    def beta_1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta_2(self) -> float:
        ...
    @beta_2.setter
    def beta_2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta_3(self) -> float:
        ...
    @beta_3.setter
    def beta_3(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def delta(self) -> float:
        ...
    @delta.setter
    def delta(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_phi1(self) -> float:
        ...
    @k_phi1.setter
    def k_phi1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_phi2(self) -> float:
        ...
    @k_phi2.setter
    def k_phi2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_psi1(self) -> float:
        ...
    @k_psi1.setter
    def k_psi1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_psi2(self) -> float:
        ...
    @k_psi2.setter
    def k_psi2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_theta1(self) -> float:
        ...
    @k_theta1.setter
    def k_theta1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_theta2(self) -> float:
        ...
    @k_theta2.setter
    def k_theta2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_z1(self) -> float:
        ...
    @k_z1.setter
    def k_z1(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k_z2(self) -> float:
        ...
    @k_z2.setter
    def k_z2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class LadrcParams:
    """
    Linear ADRC (Gao 2003) bandwidths [rad/s], all (0, inf) (section `control.ladrc`; docs/algorithm.md section 7). Observers: beta = (3 w_o, 3 w_o^2, w_o^3), stable for h w_o < 2; laws: kp = w_c^2, kd = 2 w_c.
    """
    def __init__(self) -> None:
        ...
    @property
    def omega_c_att(self) -> float:
        """
        [rad/s] phi, theta controller bandwidth
        """
    @omega_c_att.setter
    def omega_c_att(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_c_psi(self) -> float:
        """
        [rad/s] psi controller bandwidth
        """
    @omega_c_psi.setter
    def omega_c_psi(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_c_xy(self) -> float:
        """
        [rad/s] x, y controller bandwidth
        """
    @omega_c_xy.setter
    def omega_c_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_c_z(self) -> float:
        """
        [rad/s] altitude controller bandwidth
        """
    @omega_c_z.setter
    def omega_c_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_o_att(self) -> float:
        """
        [rad/s] phi, theta observer bandwidth
        """
    @omega_o_att.setter
    def omega_o_att(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_o_psi(self) -> float:
        """
        [rad/s] psi observer bandwidth
        """
    @omega_o_psi.setter
    def omega_o_psi(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_o_xy(self) -> float:
        """
        [rad/s] x, y observer bandwidth
        """
    @omega_o_xy.setter
    def omega_o_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega_o_z(self) -> float:
        """
        [rad/s] altitude observer bandwidth
        """
    @omega_o_z.setter
    def omega_o_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PidParams:
    """
    PX4-style cascade: position P, velocity PID, attitude P, rate PID (section `control.pid`; docs/algorithm.md section 7).
    """
    def __init__(self) -> None:
        ...
    @property
    def d_cutoff_hz(self) -> float:
        """
        [Hz] low-pass cut-off of every D term, (0, inf)
        """
    @d_cutoff_hz.setter
    def d_cutoff_hz(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kd_rate_rp(self) -> float:
        """
        [1] rate D on the measurement, p and q, [0, inf)
        """
    @kd_rate_rp.setter
    def kd_rate_rp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kd_rate_yaw(self) -> float:
        """
        [1] rate D on the measurement, r, [0, inf)
        """
    @kd_rate_yaw.setter
    def kd_rate_yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kd_vel_xy(self) -> float:
        """
        [1] velocity D on the measurement, x and y, [0, inf)
        """
    @kd_vel_xy.setter
    def kd_vel_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kd_vel_z(self) -> float:
        """
        [1] velocity D on the measurement, z, [0, inf)
        """
    @kd_vel_z.setter
    def kd_vel_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ki_rate_rp(self) -> float:
        """
        [1/s^2] rate I, p and q, [0, inf)
        """
    @ki_rate_rp.setter
    def ki_rate_rp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ki_rate_yaw(self) -> float:
        """
        [1/s^2] rate I, r, [0, inf)
        """
    @ki_rate_yaw.setter
    def ki_rate_yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ki_vel_xy(self) -> float:
        """
        [1/s^2] velocity I, x and y, [0, inf)
        """
    @ki_vel_xy.setter
    def ki_vel_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ki_vel_z(self) -> float:
        """
        [1/s^2] velocity I, z, [0, inf)
        """
    @ki_vel_z.setter
    def ki_vel_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_att(self) -> float:
        """
        [1/s] attitude P, phi and theta, (0, inf)
        """
    @kp_att.setter
    def kp_att(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_pos_xy(self) -> float:
        """
        [1/s] position P, x and y, (0, inf)
        """
    @kp_pos_xy.setter
    def kp_pos_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_pos_z(self) -> float:
        """
        [1/s] position P, z, (0, inf)
        """
    @kp_pos_z.setter
    def kp_pos_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_rate_rp(self) -> float:
        """
        [1/s] rate P, p and q, (0, inf)
        """
    @kp_rate_rp.setter
    def kp_rate_rp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_rate_yaw(self) -> float:
        """
        [1/s] rate P, r, (0, inf)
        """
    @kp_rate_yaw.setter
    def kp_rate_yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_vel_xy(self) -> float:
        """
        [1/s] velocity P, x and y, (0, inf)
        """
    @kp_vel_xy.setter
    def kp_vel_xy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_vel_z(self) -> float:
        """
        [1/s] velocity P, z, (0, inf)
        """
    @kp_vel_z.setter
    def kp_vel_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp_yaw(self) -> float:
        """
        [1/s] attitude P, psi, (0, inf)
        """
    @kp_yaw.setter
    def kp_yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_int_max(self) -> float:
        """
        [rad/s^2] rate integrator limit, [0, inf)
        """
    @rate_int_max.setter
    def rate_int_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_max_deg(self) -> float:
        """
        [deg/s] phi, theta rate setpoint limit, (0, inf]
        """
    @rate_max_deg.setter
    def rate_max_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def vel_int_max(self) -> float:
        """
        [m/s^2] velocity integrator limit, [0, inf)
        """
    @vel_int_max.setter
    def vel_int_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class GateParams:
    """
    The measurement gate (section `control.gate`; docs/algorithm.md section 3, step 0; not in the paper): a measured component whose innovation against a one-step prediction exceeds its gate is replaced by the prediction. Every gate (0, inf], inf: off.
    """
    def __init__(self) -> None:
        ...
    @property
    def acceleration(self) -> float:
        """
        [m/s^2] gate of u, v, w is h times this
        """
    @acceleration.setter
    def acceleration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def angle_deg(self) -> float:
        """
        [deg] gate of phi, theta, psi
        """
    @angle_deg.setter
    def angle_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def angular_acceleration_deg(self) -> float:
        """
        [deg/s^2] gate of p, q, r is h times this
        """
    @angular_acceleration_deg.setter
    def angular_acceleration_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def position(self) -> float:
        """
        [m] gate of x, y, z
        """
    @position.setter
    def position(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reinit_after(self) -> int:
        """
        [steps] rejections in a row after which the measurement is accepted and the observers re-initialised, [1, 1000000]
        """
    @reinit_after.setter
    def reinit_after(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class TrackingControllerParams:
    """
    Section `control` of a scenario.
    """
    gate: GateParams
    inner: InnerLoopParams
    ladrc: LadrcParams
    outer: OuterLoopParams
    pid: PidParams
    td: TdSetParams
    def __init__(self) -> None:
        ...
    @property
    def eso(self) -> bool:
        """
        Use the ESO estimates (the paper's with/without ESO); no effect on pid.
        """
    @eso.setter
    def eso(self, arg0: bool) -> None:
        ...
    @property
    def kind(self) -> str:
        """
        "adrc" (the paper's) | "ladrc" | "pid" (docs/algorithm.md section 7)
        """
    @kind.setter
    def kind(self, arg0: str) -> None:
        ...
    @property
    def tilt_max_deg(self) -> float:
        """
        [deg] commanded tilt limit, (0, 90)
        """
    @tilt_max_deg.setter
    def tilt_max_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_rate_max_deg(self) -> float:
        """
        [deg/s] yaw-rate reference limit, (0, inf]
        """
    @yaw_rate_max_deg.setter
    def yaw_rate_max_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class TrackingSetpoint:
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, position: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"], yaw: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    @property
    def acceleration(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m/s^2] fed forward only
        """
    @acceleration.setter
    def acceleration(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def feedforward(self) -> bool:
        """
        False (the default): position and yaw are setpoints the TDs arrange. True: position, velocity, acceleration, yaw, yaw_rate and yaw_acceleration are a trajectory used as is (e.g. a formation reference); the position and yaw TDs are bypassed.
        """
    @feedforward.setter
    def feedforward(self, arg0: bool) -> None:
        ...
    @property
    def position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m]
        """
    @position.setter
    def position(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def velocity(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m/s] fed forward only
        """
    @velocity.setter
    def velocity(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def yaw(self) -> float:
        """
        [rad]
        """
    @yaw.setter
    def yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_acceleration(self) -> float:
        """
        [rad/s^2] fed forward only
        """
    @yaw_acceleration.setter
    def yaw_acceleration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_rate(self) -> float:
        """
        [rad/s] fed forward only
        """
    @yaw_rate.setter
    def yaw_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class TrackingOutput:
    @property
    def attitude_ref(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [rad] phi_d, theta_d (eq 25), psi_sp
        """
    @property
    def rate_ref(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [rad/s] arranged attitude rates
        """
    @property
    def reinitialised(self) -> bool:
        """
        the observers were re-initialised at this step
        """
    @property
    def rejected(self) -> int:
        """
        the measurement gate's rejections at this step: bit i set when state i was replaced by its prediction
        """
    @property
    def rotor_speed(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        [rad/s] within the rotor limits
        """
    @property
    def saturated(self) -> bool:
        ...
    @property
    def valid(self) -> bool:
        """
        the command can be trusted; False: a non-finite input, no finite reset, or an internal overflow, and the command is the safe one (hover speed within the rotor limits)
        """
    @property
    def wrench(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        (F, tau_phi, tau_theta, tau_psi) applied
        """
class TrackingController:
    """
    Tracking controller of one vehicle.
    
    Parameters
    ----------
    plant : QuadrotorParams
    control : TrackingControllerParams
    control_period : float
        [s] h. A bad field raises ValueError naming its dotted path.
    """
    def __init__(self, plant: QuadrotorParams, control: TrackingControllerParams, control_period: typing.SupportsFloat | typing.SupportsIndex = 0.01) -> None:
        ...
    def reset(self, state: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"]) -> bool:
        """
        Reset at the state; False (nothing reset, every step then invalid until a finite reset) if it is not finite.
        """
    def step(self, state: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"], setpoint: TrackingSetpoint) -> TrackingOutput:
        """
        One control period; never raises. A non-finite input gives valid=False and the hover command.
        """
    @property
    def initialised(self) -> bool:
        ...
    @property
    def inner_disturbance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        estimated disturbance on (z'', phi'', theta'', psi''); zero for pid
        """
    @property
    def kind(self) -> str:
        ...
    @property
    def outer_disturbance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        [m/s^2] estimated disturbance on (u', v'); zero for pid
        """
class SimParams:
    """
    Section `sim` of a scenario.
    """
    def __init__(self) -> None:
        ...
    @property
    def collision_distance(self) -> float:
        """
        [m] two vehicles closer than this count as a collision (formation metrics), [0, inf)
        """
    @collision_distance.setter
    def collision_distance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def control_period(self) -> float:
        """
        [s] (0, 1]
        """
    @control_period.setter
    def control_period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def duration(self) -> float:
        """
        [s] [control_period, 1e6], and the record within record_budget_mb
        """
    @duration.setter
    def duration(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lanes(self) -> int:
        """
        formation only: its vehicles stepped this many at a time in SIMD lanes, 1, 2, 4 or 8 (1: one at a time; the records agree to rounding)
        """
    @lanes.setter
    def lanes(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def plant_substeps(self) -> int:
        """
        RK4 sub-steps per control period, [1, 1000]
        """
    @plant_substeps.setter
    def plant_substeps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def record_budget_mb(self) -> float:
        """
        [MB] the largest record one run may allocate (refused before the run otherwise), [1, 1e9]
        """
    @record_budget_mb.setter
    def record_budget_mb(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def record_every(self) -> int:
        """
        record the rows k = 0, e, 2e, ... and the last one (the metrics on those), [1, 1e6]
        """
    @record_every.setter
    def record_every(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def seed(self) -> int:
        """
        seed of the run's random numbers, [0, 2^63)
        """
    @seed.setter
    def seed(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class InitialState:
    """
    Section `initial` of a scenario.
    """
    def __init__(self) -> None:
        ...
    def state(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[12, 1]"]:
        """
        The 12-state vector (angles in rad).
        """
    @property
    def attitude_deg(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [deg] roll and pitch in (-80, 80)
        """
    @attitude_deg.setter
    def attitude_deg(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m]
        """
    @position.setter
    def position(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def rates(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [rad/s]
        """
    @rates.setter
    def rates(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def velocity(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m/s]
        """
    @velocity.setter
    def velocity(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
class StepReference:
    """
    Section `reference` of a tracking scenario.
    """
    def __init__(self) -> None:
        ...
    @property
    def position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m]
        """
    @position.setter
    def position(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def psi_deg(self) -> float:
        """
        [deg]
        """
    @psi_deg.setter
    def psi_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class TrackingScenario:
    """
    One Simulation-1 run; the sections mirror the scenario file.
    """
    control: TrackingControllerParams
    disturbance: GustParams
    initial: InitialState
    plant: QuadrotorParams
    reference: StepReference
    sensors: SensorParams
    sim: SimParams
    truth: TruthParams
    wind: WindParams
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, other: TrackingScenario) -> None:
        """
        A copy.
        """
    def validate(self) -> typing.Any:
        """
        None if valid, else (dotted path, message).
        """
class PairControllerParams:
    """
    Table 2: one pair controller (eq 8-12); channels x, y, z, psi.
    """
    def __init__(self) -> None:
        ...
    def internal_loop_multiplier(self, channel: typing.SupportsInt | typing.SupportsIndex, h: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        1 - h beta_1 - h k delta^(alpha-1): the ESO closed with law (9); a magnitude >= 1 grows without bound.
        """
    def validate(self, h: typing.SupportsFloat | typing.SupportsIndex) -> typing.Any:
        """
        None if valid at the pair's sample period h, else (field, message).
        """
    @property
    def acceleration_feedforward(self) -> str:
        """
        derivative | rate | none
        """
    @acceleration_feedforward.setter
    def acceleration_feedforward(self, arg0: str) -> None:
        ...
    @property
    def alpha(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        ...
    @alpha.setter
    def alpha(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> None:
        ...
    @property
    def alpha_ob(self) -> float:
        ...
    @alpha_ob.setter
    def alpha_ob(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta_1(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        ...
    @beta_1.setter
    def beta_1(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> None:
        ...
    @property
    def beta_2(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        ...
    @beta_2.setter
    def beta_2(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> None:
        ...
    @property
    def delta(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        ...
    @delta.setter
    def delta(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> None:
        ...
    @property
    def delta_ob(self) -> float:
        ...
    @delta_ob.setter
    def delta_ob(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def k(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        ...
    @k.setter
    def k(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> None:
        ...
    @property
    def predictor(self) -> str:
        """
        paper (eq 10-12; true) | none (false) | smith
        """
    @predictor.setter
    def predictor(self, arg1: typing.Any) -> None:
        ...
    @property
    def td_h0(self) -> float:
        ...
    @td_h0.setter
    def td_h0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def td_r(self) -> float:
        ...
    @td_r.setter
    def td_r(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FormationParams(PairControllerParams):
    """
    Section `formation`: the ground station's pair controllers (PairControllerParams, Table 2) and what the station does around them.
    """
    def __init__(self) -> None:
        ...
    def station_period(self, h: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        The ground station's period with control period h.
        """
    def validate(self, h: typing.SupportsFloat | typing.SupportsIndex) -> typing.Any:
        """
        None if valid with the vehicles' control period h, else (field, message).
        """
    @property
    def leader_feedforward(self) -> str:
        """
        none | measured | reference: the leader's velocity and yaw rate (eq 7's f) fed forward
        """
    @leader_feedforward.setter
    def leader_feedforward(self, arg0: str) -> None:
        ...
    @property
    def leader_yaw_rate_max_deg(self) -> float:
        """
        [deg/s] the fastest the leader's yaw reference (the formation's frame) may turn; inf: off
        """
    @leader_yaw_rate_max_deg.setter
    def leader_yaw_rate_max_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        """
        [s] the ground station's own period: a whole multiple or divisor of the control period; 0: it
        """
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def reference_leash(self) -> float:
        """
        [m] anti-windup of the integrated reference; inf: off
        """
    @reference_leash.setter
    def reference_leash(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PairController:
    """
    The ground station's controller of one pair (eq 8-12).
    """
    def __init__(self, params: PairControllerParams, h: typing.SupportsFloat | typing.SupportsIndex, tau: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    def reset(self, lam: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"], command: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"] = ...) -> None:
        """
        Reset at lambda and the current command; ValueError (nothing reset) if either is not finite.
        """
    def step(self, lam: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"], lam_ref: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"]) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]]:
        """
        One sample: (u, u_rate, U) in the leader frame.
        """
    @property
    def disturbance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
        """
        The ESOs' estimates of f + Delta (eq 7).
        """
class LeaderTrajectory:
    """
    Section `leader`: the mission trajectory (ramp, circle, waypoints).
    """
    def __init__(self) -> None:
        ...
    def sample(self, t: typing.SupportsFloat | typing.SupportsIndex) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"], float]:
        """
        (position, velocity, acceleration, yaw) at time t.
        """
    @property
    def angular_rate(self) -> float:
        ...
    @angular_rate.setter
    def angular_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def center(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @center.setter
    def center(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def psi_deg(self) -> float:
        """
        [deg] yaw (along_path: an offset to the heading)
        """
    @psi_deg.setter
    def psi_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def radius(self) -> float:
        ...
    @radius.setter
    def radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @start.setter
    def start(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def trajectory(self) -> str:
        """
        ramp | circle | waypoints
        """
    @trajectory.setter
    def trajectory(self, arg0: str) -> None:
        ...
    @property
    def velocity(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @velocity.setter
    def velocity(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def waypoints(self) -> list[typing.Annotated[list[float], "FixedSize(4)"]]:
        """
        [[t, x, y, z], ...]
        """
    @waypoints.setter
    def waypoints(self, arg0: collections.abc.Sequence[typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(4)"]]) -> None:
        ...
    @property
    def yaw(self) -> str:
        """
        constant | along_path
        """
    @yaw.setter
    def yaw(self, arg0: str) -> None:
        ...
class NoiseParams:
    """
    Section `noise`: the ground station's measurement error.
    """
    def __init__(self) -> None:
        ...
    @property
    def position_std(self) -> float:
        """
        [m]
        """
    @position_std.setter
    def position_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_std_deg(self) -> float:
        """
        [deg]
        """
    @yaw_std_deg.setter
    def yaw_std_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class EventParams:
    """
    Section `events`.
    """
    def __init__(self) -> None:
        ...
    @property
    def leader_failure_at(self) -> float:
        """
        [s] inf: never
        """
    @leader_failure_at.setter
    def leader_failure_at(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def link_outages(self) -> list[typing.Annotated[list[float], "FixedSize(3)"]]:
        """
        [[vehicle, start, end], ...], vehicles numbered from 1
        """
    @link_outages.setter
    def link_outages(self, arg0: collections.abc.Sequence[typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]]) -> None:
        ...
class LinkParams:
    """
    Section `link`: faults of every radio link, and the vehicles' failsafe.
    """
    def __init__(self) -> None:
        ...
    @property
    def failsafe_timeout(self) -> float:
        """
        [s] silence before a vehicle holds position
        """
    @failsafe_timeout.setter
    def failsafe_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def jitter_max(self) -> float:
        """
        [s] delay tau + U[0, jitter_max]
        """
    @jitter_max.setter
    def jitter_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def loss_burst_length(self) -> float:
        """
        mean packets per run of losses, [1, inf)
        """
    @loss_burst_length.setter
    def loss_burst_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def loss_probability(self) -> float:
        """
        [0, 1)
        """
    @loss_probability.setter
    def loss_probability(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class VehicleConfig:
    """
    One entry of `vehicles` (the first is the leader).
    """
    def __init__(self) -> None:
        ...
    @property
    def delay(self) -> float:
        """
        [s] tau of its link
        """
    @delay.setter
    def delay(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        [m]
        """
    @position.setter
    def position(self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]) -> None:
        ...
    @property
    def psi_deg(self) -> float:
        """
        [deg]
        """
    @psi_deg.setter
    def psi_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FormationInterval:
    """
    One entry of `schedule`: lists with one entry per follower.
    """
    def __init__(self) -> None:
        ...
    @property
    def lambda_psi_deg(self) -> list[float]:
        """
        [deg]
        """
    @lambda_psi_deg.setter
    def lambda_psi_deg(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def lambda_x(self) -> list[float]:
        """
        [m]
        """
    @lambda_x.setter
    def lambda_x(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def lambda_y(self) -> list[float]:
        """
        [m]
        """
    @lambda_y.setter
    def lambda_y(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def lambda_z(self) -> list[float]:
        """
        [m]
        """
    @lambda_z.setter
    def lambda_z(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def t0(self) -> float:
        """
        [s]
        """
    @t0.setter
    def t0(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class FormationScenario:
    """
    One Simulation-2 run; the defaults are the paper's set-up.
    """
    control: TrackingControllerParams
    disturbance: GustParams
    events: EventParams
    formation: FormationParams
    leader: LeaderTrajectory
    link: LinkParams
    noise: NoiseParams
    plant: QuadrotorParams
    sensors: SensorParams
    sim: SimParams
    truth: TruthParams
    wind: WindParams
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, other: FormationScenario) -> None:
        """
        A copy.
        """
    def validate(self) -> typing.Any:
        ...
    @property
    def schedule(self) -> list[FormationInterval]:
        ...
    @schedule.setter
    def schedule(self, arg0: collections.abc.Sequence[FormationInterval]) -> None:
        ...
    @property
    def vehicles(self) -> list[VehicleConfig]:
        ...
    @vehicles.setter
    def vehicles(self, arg0: collections.abc.Sequence[VehicleConfig]) -> None:
        ...
def fal(e: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], alpha: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], delta: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    Han's fal (paper eq 8), element-wise.
    
    Parameters
    ----------
    e : float or array_like
        Error.
    alpha : float or array_like
        Exponent, in (0, 1].
    delta : float or array_like
        Half-width of the linear zone, > 0.
    
    Returns
    -------
    float or numpy.ndarray
        ``|e|**alpha * sign(e)`` where ``|e| > delta``, else ``e / delta**(1 - alpha)`` (NaN where ``e`` is NaN).
    
    Raises
    ------
    ValueError
        ``alpha`` or ``delta`` outside its range (named).
    """
def fhan(x1: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x2: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], r: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], h0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    Han's time-optimal synthesis function (the paper's ``fst`` of eq 11), element-wise.
    
    Parameters
    ----------
    x1, x2 : float or array_like
        Position and rate error of the double integrator.
    r : float or array_like
        Speed factor (acceleration bound), > 0.
    h0 : float or array_like
        Filter factor, > 0.
    
    Returns
    -------
    float or numpy.ndarray
        The acceleration in ``[-r, r]`` (NaN where ``x1`` or ``x2`` is NaN).
    
    Raises
    ------
    ValueError
        ``r`` or ``h0`` outside its range (named).
    """
def follower_input(leader: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"], follower: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Eq 7's u.
    """
def formation_f(lam: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"], leader: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Eq 7's f (erratum 4 fixed).
    """
def formation_preset(name: str) -> FormationScenario:
    """
    The C++ copy of a shipped preset (quadform/sim/presets.hpp), for C++ users and tests.
    
    The TOML files in quadform/presets are the source of truth; tests/test_presets.py pins this copy equal to
    them field by field.
    """
def grid_formation(base: FormationScenario, followers: typing.SupportsInt | typing.SupportsIndex, spacing: typing.SupportsFloat | typing.SupportsIndex = 4.0, columns: typing.SupportsInt | typing.SupportsIndex = 0) -> FormationScenario:
    """
    `base` with a leader at the origin and `followers` on a grid behind it, `columns` per row (0: square), `spacing` m apart, held as one interval; delays 0.05 .. 0.15 s (quadform::grid_formation).
    """
def relative_rate(leader: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"], follower: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Eq 3.
    """
def relative_state(leader: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"], follower: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[12, 1]"]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 1]"]:
    """
    Eq 2: (lambda_x, lambda_y, lambda_z, lambda_psi) of a follower in the leader's yaw frame.
    """
def simulate_formation(scenario: FormationScenario, threads: typing.SupportsInt | typing.SupportsIndex = 1, keep_arrays: bool = True) -> dict:
    """
    Run Simulation 2 in the compiled engine.
    
    Parameters
    ----------
    scenario : FormationScenario
        Validated first; a bad field raises ValueError naming its dotted path.
    threads : int
        Threads that share the vehicles of each step (1: this one only; at most one per vehicle). The results are
        bitwise the same for any number.
    keep_arrays : bool
        False returns the metrics and flags only (the arrays None; the record is freed before the return).
    
    Returns
    -------
    dict
        2-D arrays with the vehicles side by side (``state`` (n, 12 N), ``lam`` (n, 4 N), ...), ``leader`` (n,)
        0-based, ``diverged``, ``diverged_at``, ``failed_leader``, ``new_leader``, ``failed_at``,
        ``gate_rejections``, ``gate_reinits`` (summed over the vehicles), ``metrics`` (the formation metrics dict of
        the README, computed in C++). Ctrl-C ends the run within about a thousand steps and raises KeyboardInterrupt.
    """
def simulate_formation_batch(scenarios: collections.abc.Sequence[FormationScenario], threads: typing.SupportsInt | typing.SupportsIndex = 0, validate: bool = True, keep_arrays: bool = True) -> list:
    """
    Simulation 2 for each scenario on a pool of threads (0: all); results do not depend on the thread count. Each thread reuses one record; keep_arrays=True copies each run's rows into slabs its arrays view, keep_arrays=False returns the metrics and flags only (arrays None).
    """
def simulate_tracking(scenario: TrackingScenario) -> dict:
    """
    Run Simulation 1 in the compiled engine.
    
    Parameters
    ----------
    scenario : TrackingScenario
        Validated first; a bad field raises ValueError naming its dotted path.
    
    Returns
    -------
    dict
        ``t`` (n,), ``state`` (n, 12), ``reference`` (n, 12), ``control`` (n, 4, applied F and torques),
        ``rotor_speed`` (n, 4), ``diverged``, ``diverged_at``, ``saturated_steps``, ``gate_rejections`` (steps at
        which the measurement gate replaced a component), ``gate_reinits``, ``metrics`` (the metrics dict of the
        README, computed in C++). Ctrl-C ends the run within about a thousand steps and raises KeyboardInterrupt.
    """
def simulate_tracking_batch(scenarios: collections.abc.Sequence[TrackingScenario], threads: typing.SupportsInt | typing.SupportsIndex = 0, validate: bool = True, keep_arrays: bool = True) -> list:
    """
    Simulation 1 for each scenario on a pool of threads.
    
    Parameters
    ----------
    scenarios : list of TrackingScenario
    threads : int
        0: all hardware threads. The results do not depend on it.
    validate : bool
        Ignored: every scenario is validated (an invalid one is a ValueError naming its run and field).
    keep_arrays : bool
        Each thread records into one buffer that it reuses, so the batch allocates a record per thread instead of
        one per run. True copies each run's rows into slabs (8 MB, or one run's arrays if larger; huge pages where
        the system has them) that its arrays view; a slab is freed with the last array viewing it. False returns
        the metrics and flags only (the arrays are None).
    
    Returns
    -------
    list of dict
        As :func:`simulate_tracking`, in the order of `scenarios`.
    """
def to_earth_frame(m: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[4, 1]"], psi_leader: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
    """
    Eq 13.
    """
def tracking_preset(name: str) -> TrackingScenario:
    """
    The C++ copy of a shipped preset (quadform/sim/presets.hpp), for C++ users and tests.
    
    The TOML files in quadform/presets are the source of truth; tests/test_presets.py pins this copy equal to
    them field by field.
    """
@typing.overload
def validate_batch(scenarios: collections.abc.Sequence[TrackingScenario], threads: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
    """
    Validate every scenario in parallel; ValueError names the first bad run and its field.
    """
@typing.overload
def validate_batch(scenarios: collections.abc.Sequence[FormationScenario], threads: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
    """
    Validate every scenario in parallel; ValueError names the first bad run and its field.
    """
def vehicle_stream_normals(seed: typing.SupportsInt | typing.SupportsIndex, vehicle: typing.SupportsInt | typing.SupportsIndex, purpose: typing.SupportsInt | typing.SupportsIndex, n: typing.SupportsInt | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    The first n normals of a vehicle's stream (purpose 0 truth, 1 gust phase, 2 wind, 3 sensors): Phi^-1 by AS 241 of one output each (docs/algorithm.md section 6), to cross-check the reference bit for bit.
    """
def vehicle_stream_uniforms(seed: typing.SupportsInt | typing.SupportsIndex, vehicle: typing.SupportsInt | typing.SupportsIndex, purpose: typing.SupportsInt | typing.SupportsIndex, n: typing.SupportsInt | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    The first n uniforms of a vehicle's stream (purpose 0 truth, 1 gust phase, 2 wind, 3 sensors): the portable SplitMix64 of docs/algorithm.md section 6, to cross-check the reference.
    """
__version__: str = '0.1.0'
