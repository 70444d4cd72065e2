"""The grid of a sweep: its axes (:class:`Axis`, :func:`parse_axis`), their cartesian product
(:func:`grid_points`) and each point's overrides (:func:`point_overrides`), checked before any run
(:func:`build_grid`)."""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence, TypeAlias

from ..scenarios import ScenarioError, toml_value
from .cells import _text

SPECIAL_AXES = ("tau_scale", "seed")


@dataclass(frozen=True)
class Axis:
    """One axis of a grid: a dotted override path (or ``tau_scale`` / ``seed``) and its values."""

    name: str
    values: tuple[Any, ...]


#: The axes :func:`build_grid` takes: each an :class:`Axis`, a text as ``--axis`` gives it (:func:`parse_axis`) or a
#: ``(name, values)`` pair; or a mapping of name to values.
AxesLike: TypeAlias = Iterable[Axis | str | tuple[str, Sequence[Any]]] | Mapping[str, Sequence[Any]]


def parse_axis(text: str) -> Axis:
    """``"formation.k=0.5,0.6,0.7"`` (the CLI's ``--axis``) as an Axis; the values are TOML values, like
    ``--set`` (numbers, true/false, quoted strings, lists: ``formation.k=[0.5,0.5,0.5,0.5],[0.7,0.7,0.7,0.7]``)."""
    path, sep, rest = text.partition("=")
    path = path.strip()
    if not sep or not path or not rest.strip():
        raise ScenarioError(f"--axis {text!r}: expected path=value,value,..., e.g. formation.k=0.5,0.6,0.7")
    try:
        values = toml_value(f"[{rest.strip()}]")
    except tomllib.TOMLDecodeError:
        raise ScenarioError(
            f"--axis {text!r}: {rest.strip()!r} is not a comma-separated list of numbers, true/false, "
            f"lists or quoted strings"
        ) from None
    return Axis(path, tuple(values))


def _as_axes(axes: AxesLike) -> list[Axis]:
    if isinstance(axes, Mapping):
        axes = list(axes.items())
    out = []
    for a in axes:
        if isinstance(a, Axis):
            out.append(a)
        elif isinstance(a, str):
            out.append(parse_axis(a))
        else:
            name, values = a
            if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                raise ScenarioError(f"axis {name!r}: expected a list of values, got {values!r}")
            out.append(Axis(str(name), tuple(values)))
    return out


def _check_axes(kind: str, axes: list[Axis]) -> None:
    if not axes:
        raise ScenarioError("a sweep needs at least one axis (--axis path=value,value,...)")
    seen: set[str] = set()
    for a in axes:
        if not a.name or any(not part for part in a.name.split(".")):
            raise ScenarioError(f"axis {a.name!r}: not a dotted path such as 'formation.k', nor tau_scale or seed")
        if a.name in seen:
            raise ScenarioError(f"axis {a.name!r} is given twice")
        seen.add(a.name)
        if not a.values:
            raise ScenarioError(f"axis {a.name!r} has no values")
    if "tau_scale" in seen:
        if kind != "formation":
            raise ScenarioError("axis 'tau_scale' applies to formation runs only (it scales the link delays)")
        clash = [a.name for a in axes if a.name == "vehicles" or a.name.startswith("vehicles.")]
        if clash:
            raise ScenarioError(f"axis 'tau_scale' sets every vehicle's delay; it cannot be combined with {clash[0]!r}")
        for v in next(a for a in axes if a.name == "tau_scale").values:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0.0 or not math.isfinite(v):
                raise ScenarioError(f"axis 'tau_scale': value {v!r} is out of range: allowed a number in [0, inf)")
    if "seed" in seen and "sim.seed" in seen:
        raise ScenarioError("axes 'seed' and 'sim.seed' are the same field; give one of them")


def preset_delays(preset: str | Path, base: Mapping[str, Any] | None = None) -> list[float]:
    """The link delay of every vehicle of a formation preset (with the fixed overrides `base`), in order."""
    from ..api import scenario

    return [v.delay for v in scenario("formation", preset, dict(base or {}))[0].vehicles]


def grid_points(axes: list[Axis]) -> list[dict[str, Any]]:
    """The cartesian product of the axes, first axis slowest: one ``{axis name: value}`` per run."""
    return [dict(zip([a.name for a in axes], combo)) for combo in itertools.product(*[a.values for a in axes])]


def _array_sizes(kind: str, preset: str, base: Mapping[str, Any], names: Iterable[str]) -> dict[str, int]:
    """The axes whose field is a fixed-size array of numbers (``formation.k``: one per channel x y z psi), with
    its size; a single number on such an axis sets every entry (``formation.k=0.5`` is ``[0.5, 0.5, 0.5, 0.5]``)."""
    import numpy as np

    from ..api import scenario

    obj = scenario(kind, preset, dict(base))[0]
    sizes = {}
    for name in names:
        value: Any = obj
        for part in name.split("."):
            if isinstance(value, list) and part.isdigit() and int(part) < len(value):
                value = value[int(part)]
            elif not isinstance(value, (list, np.ndarray)) and hasattr(type(value), part):
                value = getattr(value, part)
            else:
                value = None  # an unknown path: reported by the scenario check
                break
        if isinstance(value, np.ndarray) and value.ndim == 1:
            sizes[name] = int(value.size)
    return sizes


def point_overrides(point: Mapping[str, Any], base: Mapping[str, Any] | None = None,
                    delays: Sequence[float] | None = None,
                    array_sizes: Mapping[str, int] | None = None) -> dict[str, Any]:
    """The overrides of one grid point: the fixed ones `base`, then each axis (``tau_scale`` expanded into
    ``vehicles.<i>.delay = delays[i] * tau_scale``, ``seed`` into ``sim.seed``, a number on an axis of
    `array_sizes` repeated into a list of that size)."""
    out = dict(base or {})
    for name, value in point.items():
        if name == "tau_scale":
            if delays is None:
                raise ScenarioError("axis 'tau_scale' needs the preset's delays")
            for i, d in enumerate(delays):
                out[f"vehicles.{i}.delay"] = d * value
        elif name == "seed":
            out["sim.seed"] = value
        elif array_sizes and name in array_sizes and isinstance(value, (int, float)) and not isinstance(value, bool):
            out[name] = [value] * array_sizes[name]
        else:
            out[name] = value
    return out


@dataclass
class Grid:
    """A validated grid: the axes, one point and one overrides dict per run (same order)."""

    kind: str
    preset: str
    axes: list[Axis]
    points: list[dict[str, Any]]
    overrides: list[dict[str, Any]]


def build_grid(kind: str, preset: str | Path, axes: AxesLike, base: Mapping[str, Any] | None = None) -> Grid:
    """Expand and check a grid: every run's scenario is built (cheaply, without running it), so that a bad
    path, type or value is a ValueError naming the axis before anything runs."""
    from ..api import KINDS, scenario

    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not one of: {', '.join(KINDS)}")
    axes = _as_axes(axes)
    _check_axes(kind, axes)
    preset = str(preset)
    base = dict(base or {})
    try:
        scenario(kind, preset, base)
    except ScenarioError as exc:
        raise ScenarioError(f"--set: {exc}") from None
    delays = preset_delays(preset, base) if any(a.name == "tau_scale" for a in axes) else None
    sizes = _array_sizes(kind, preset, base, [a.name for a in axes if a.name not in SPECIAL_AXES])
    # Check each value of each axis once (with the other axes at their first value), then every run.
    first = {a.name: a.values[0] for a in axes}
    for a in axes:
        for v in a.values:
            try:
                scenario(kind, preset, point_overrides({**first, a.name: v}, base, delays, sizes))
            except ScenarioError as exc:
                raise ScenarioError(f"axis {a.name}={_text(v)}: {exc}") from None
    points = grid_points(axes)
    overrides = [point_overrides(p, base, delays, sizes) for p in points]
    for p, o in zip(points, overrides):
        try:
            scenario(kind, preset, o)
        except ScenarioError as exc:
            where = ", ".join(f"{k}={_text(v)}" for k, v in p.items())
            raise ScenarioError(f"grid point {where}: {exc}") from None
    return Grid(kind, preset, axes, points, overrides)
