"""Type aliases shared by the reference's modules (annotations only; nothing here runs in a simulation).

* :data:`FloatArray` -- a NumPy array of float64 (states, wrenches, per-channel vectors);
* :data:`Vector` -- a vector argument: an array, or a sequence of floats (a list or tuple, e.g. a TOML array);
* :data:`Scenario` -- what :func:`.tracking.load_scenario` reads: a TOML path, a nested dict, or a dict with
  dotted keys;
* :data:`Params` -- a plain parameter dict built from a scenario's TOML sections (:func:`.tracking.tracking_params`,
  :func:`.formation.formation_params`, :func:`.plant.plant_params`, ...): floats, arrays, strings and nested
  dicts side by side, so its values are untyped;
* :data:`Memory` -- a controller's memory, a flat dict of arrays (float64, and the gate's int64 counts and
  0-d bool, :mod:`.gate`);
* :data:`Record` -- a dict of results (a controller step's ``out``, a simulation's recorded run): arrays,
  floats, ints, bools and None side by side.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray", "Vector", "Scenario", "Params", "Memory", "Record"]

FloatArray: TypeAlias = NDArray[np.float64]
Vector: TypeAlias = FloatArray | Sequence[float]
Scenario: TypeAlias = str | os.PathLike[str] | Mapping[str, Any]
Params: TypeAlias = dict[str, Any]
Memory: TypeAlias = dict[str, NDArray[Any]]
Record: TypeAlias = dict[str, Any]
