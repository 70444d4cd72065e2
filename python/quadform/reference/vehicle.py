"""One vehicle: its true plant, its sensors, its onboard tracking controller and its link receiver.

The block both simulations fly (docs/algorithm.md sections 4, 5 and 6): Simulation 1 is one vehicle given a
setpoint; in Simulation 2 every vehicle's :class:`~.receiver.Receiver` turns the packets of its radio link
into a feed-forward reference.  Per control period, in the order of section 6 ("One step"):

1. :meth:`Vehicle.measure` -- the sensors measure the true state (:class:`~.sensors.Sensors`);
2. (formation) the ground station and the link, then :meth:`Vehicle.setpoint` -- the receiver's reference;
3. :meth:`Vehicle.control` -- the tracking controller (section 3, or the baseline of ``control.kind``,
   section 7) steps on the *measurement*, through the measurement gate of section 3, step 0 (it counts the
   steps with a rejection, ``gate_rejections``, and the gate's re-initialisations, ``gate_reinits``);
4. :meth:`Vehicle.advance` -- the period's wind is taken (:class:`~.wind.Wind`), the true plant is
   integrated with the rotor command held through the motors, the vehicle's own gust and its drag
   (:class:`~.truth.TruePlant`).

The controller only knows the nominal ``[plant]``; the true vehicle is drawn from ``[truth]`` on the
vehicle's own streams (:mod:`.rng`; vehicle i's keys ``derive_seed(sim.seed, 2^32 + 16 i + purpose)``).
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from ._typing import FloatArray, Params, Record, Vector
from .receiver import Receiver
from .rng import GUST, SENSORS, TRUTH, WIND, vehicle_stream
from .sensors import Sensors
from .tracking import controller_reset, controller_step
from .truth import TruePlant, draw_truth, gust_phase
from .wind import Wind

__all__ = ["Vehicle"]


class Vehicle:
    """Vehicle ``index`` (0-based, in the order of the scenario) of a run.

    ``tracking``: :func:`~.tracking.tracking_params` (the nominal plant, the controller gains, ``h``, the
    sub-steps, and ``world`` = :func:`~.truth.world_params`); ``state0``: its initial 12-vector (the
    controller is reset on it: the initial state is known, no measurement is drawn for the reset);
    ``receiver``: its link receiver (formation) or None (Simulation 1).
    """

    def __init__(self, index: int, tracking: Params, state0: Vector, eso: bool = True,
                 receiver: Receiver | None = None) -> None:
        world = tracking["world"]
        seed = world["seed"]
        self.index = int(index)
        self.tracking = tracking
        self.eso = bool(eso)
        self.h = tracking["h"]
        self.substeps = tracking["substeps"]
        true = draw_truth(tracking["plant"], world["truth"], vehicle_stream(seed, index, TRUTH))
        phase = gust_phase(vehicle_stream(seed, index, GUST)) if world["independent"] else None
        self.plant = TruePlant(true, state0, phase)
        self.wind = Wind(world["wind"], self.h, vehicle_stream(seed, index, WIND))
        self.sensors = Sensors(world["sensors"], vehicle_stream(seed, index, SENSORS))
        self.memory = controller_reset(self.plant.state, tracking)  # of control.kind (section 7)
        self.receiver = receiver
        self.measured = self.plant.state.copy()
        self.out: Record | None = None
        self.gate_rejections = 0  # controller steps at which the gate rejected some component (section 3, step 0)
        self.gate_reinits = 0     # the gate's re-initialisations of the observers

    @property
    def state(self) -> FloatArray:
        """The true 12-vector (section 2 columns)."""
        return self.plant.state

    @property
    def true_params(self) -> Params:
        return self.plant.params

    def measure(self) -> FloatArray:
        """Step 1: the sensors' measurement of the true state at this row (drawn once per row)."""
        self.measured = self.sensors.measure(self.plant.state)
        return self.measured

    def setpoint(self, k: int, t_k: float) -> FloatArray:
        """The receiver's feed-forward reference at step ``k`` (formation only)."""
        assert self.receiver is not None  # formation vehicles have a receiver
        return self.receiver.setpoint(k, t_k, self.measured)

    def control(self, setpoint: ArrayLike | None = None, feedforward: ArrayLike | None = None) -> Record:
        """Step 4: the tracking controller of ``control.kind`` (sections 3, 7) on the measurement; its output."""
        self.memory, self.out = controller_step(
            self.memory, self.measured, setpoint, self.tracking, eso=self.eso, feedforward=feedforward
        )
        self.gate_rejections += int(self.out["rejected"] != 0)
        self.gate_reinits += int(self.out["reinitialised"])
        return self.out

    def advance(self, t_k: float) -> FloatArray:
        """Step 5: the period's wind, then the true plant integrated to ``t_k + h``; the new true state."""
        assert self.out is not None  # the controller has stepped (control()) at this row
        w_air = self.wind.air_velocity()
        self.wind.advance()
        return self.plant.step(
            t_k, self.h, self.substeps, self.out["rotor_speed"], self.out["rotor_speed_squared"], w_air
        )
