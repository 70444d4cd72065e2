"""The vehicle's side of the radio link (docs/algorithm.md section 5, "What crosses the radio").

A :class:`Receiver` turns what its :class:`~.formation.Link` delivers into the vehicle's feed-forward
reference ``(p_ref[3], v_ref[3], a_ref[3], psi_ref, r_ref, r_ref')``:

* the newest packet received (by stamp; the link ignores older ones arriving late);
* between packets the last reference flown on at its velocity from the sample it arrived,
  ``p = p_ref + (t - t_arrival) v_ref``, ``psi = psi_ref + (t - t_arrival) r_ref`` (with a packet every
  step this is the packet itself);
* the failsafe: nothing new for ``link.failsafe_timeout`` (``t_k - t_arrival > timeout - 1e-9``, ``t_arrival``
  0 before the first packet) holds the position and yaw the vehicle *measures* at that step (zero velocity,
  acceleration and rates) until a newer packet arrives;
* a failed leader (:meth:`Receiver.stop_following`) holds the position and yaw it measured at the failure,
  ignores the link and is never in failsafe.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._typing import FloatArray, Vector

if TYPE_CHECKING:
    from .formation import Link

__all__ = ["hold_reference", "Receiver"]

#: Tolerance on times, against rounding of ``k h`` (as in the formation module).
_T_EPS = 1e-9


def hold_reference(measured: Vector) -> FloatArray:
    """The feed-forward reference that holds the measured position and yaw: ``(p, 0, 0, psi, 0, 0)``."""
    s = np.asarray(measured, dtype=float)
    return np.concatenate([s[0:3], np.zeros(6), [s[8], 0.0, 0.0]])


class Receiver:
    """One vehicle's receiver on ``link`` (a :class:`~.formation.Link`), control period ``h``."""

    def __init__(self, link: Link, h: float, failsafe_timeout: float) -> None:
        self.link = link
        self.h = float(h)
        self.timeout = float(failsafe_timeout)
        self.failsafe_hold: FloatArray | None = None  # the failsafe's fixed reference, while on
        self.fixed: FloatArray | None = None          # a failed leader's fixed reference
        self.failsafe = False                          # whether the last setpoint was the failsafe's

    def stop_following(self, measured: Vector) -> None:
        """The vehicle (a failed leader) stops following the ground station: it holds what it measures now."""
        self.fixed = hold_reference(measured)
        self.failsafe_hold = None

    def setpoint(self, k: int, t_k: float, measured: Vector) -> FloatArray:
        """The reference at step ``k`` (``t_k``), given the vehicle's own measurement at that step."""
        self.failsafe = False
        if self.fixed is not None:
            return self.fixed.copy()
        packet = self.link.receive(k)
        since = t_k - self.link.arrival_step * self.h
        if self.link.fresh:
            self.failsafe_hold = None
        elif since > self.timeout - _T_EPS and self.failsafe_hold is None:
            self.failsafe_hold = hold_reference(measured)
        if self.failsafe_hold is not None:
            self.failsafe = True
            return self.failsafe_hold.copy()
        # Dead reckoning on the newest packet from the sample it arrived (on Python floats):
        # p = p_ref + since v_ref, psi = psi_ref + since r_ref.
        _, x, y, z, u, v, w, a_x, a_y, a_z, psi, r, r_dot = packet.tolist()
        return np.array([x + since * u, y + since * v, z + since * w, u, v, w, a_x, a_y, a_z, psi + since * r, r,
                         r_dot])
