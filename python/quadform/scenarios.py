"""Scenario files: the presets shipped in the package, dotted overrides, and conversion to the compiled structs.

A scenario is a TOML file whose sections mirror the compiled parameter structs one to one
(``plant.mass`` is ``TrackingScenario().plant.mass``). Unknown keys, wrong types and values out of range are
errors that name the file, the dotted path and the problem. A file may be written on others (its top-level
``base``, see `compose`): the shipped presets are, each listing only what it changes.
"""

from __future__ import annotations

import functools
import sys
import tomllib
from pathlib import Path
from typing import Any, Mapping

import numpy as np

PRESETS_DIR = Path(__file__).parent / "presets"
PRESET_NAMES = ("paper", "tuned", "robust")


class ScenarioError(ValueError):
    """A scenario file or override that cannot be flown; the message names the source and the dotted path.

    A subclass of ValueError, raised by every public function that takes a scenario, an override or an option
    (also for a bad batch, thread count or animation option).
    """


def preset_path(kind: str, preset: str | Path) -> Path:
    """The file of a named preset (``paper``, ``tuned``, ``robust``) of `kind`, or `preset` itself if it is a path.

    Parameters
    ----------
    kind : {"tracking", "formation"}
        The simulation: the preset files are ``<kind>_<preset>.toml`` in ``quadform/presets``.
    preset : str or Path
        A preset name (:data:`PRESET_NAMES`) or the path of an existing file.

    Returns
    -------
    Path
        The scenario file.

    Raises
    ------
    ScenarioError
        `preset` is neither a preset name nor an existing file.
    """
    if isinstance(preset, str) and preset in PRESET_NAMES:
        return PRESETS_DIR / f"{kind}_{preset}.toml"
    path = Path(preset)
    if not path.is_file():
        raise ScenarioError(
            f"preset {str(preset)!r}: not a preset name ({', '.join(PRESET_NAMES)}) nor an existing file"
        )
    return path


def load_document(path: Path, data: bytes | None = None) -> dict[str, Any]:
    """Parse a TOML scenario file (or its bytes `data`, already read), with the files its ``base`` names
    composed under it (:func:`compose`); any error names the file.

    Parameters
    ----------
    path : Path
        The file (read unless `data` is given; its name starts the error messages; its bases are found
        beside it).
    data : bytes, optional
        The file's content, already read.

    Returns
    -------
    dict
        The composed document (sections as nested dicts), without ``base``.

    Raises
    ------
    ScenarioError
        Not valid TOML, not UTF-8, nested too deep, unreadable, or a bad ``base``.
    """
    return compose(parse_document(path, data), path)


def parse_document(path: Path, data: bytes | None = None) -> dict[str, Any]:
    """Parse one TOML scenario file as it is written (its ``base`` not applied); any error names the file.

    Parameters
    ----------
    path : Path
        The file (read unless `data` is given; its name starts the error messages).
    data : bytes, optional
        The file's content, already read.

    Returns
    -------
    dict
        The parsed document (sections as nested dicts).

    Raises
    ------
    ScenarioError
        Not valid TOML, not UTF-8, nested too deep, or unreadable.
    """
    try:
        return tomllib.loads((path.read_bytes() if data is None else data).decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path.name}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path.name}: not UTF-8 text (byte {exc.start}): a scenario is a TOML file") from None
    except RecursionError:
        raise ScenarioError(f"{path.name}: nested too deep to be a scenario file") from None
    except OSError as exc:
        raise ScenarioError(f"{path.name}: cannot be read: {exc.strerror or exc}") from None


#: How deep bases may nest (a preset on a preset on ...); deeper is refused as a likely cycle of copies.
MAX_BASE_DEPTH = 8


def compose(doc: Mapping[str, Any], path: Path, _chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """`doc` (the file `path` as parsed) on top of the files its top-level ``base`` names.

    ``base = "tracking_paper.toml"`` starts from every section of that file; a list starts from each entry in
    turn, an entry being a file name or ``{ file = "...", sections = ["plant", "control"] }`` (only those
    sections). Names are relative to the file's folder; a base may have a base of its own. Tables merge key by
    key, later over earlier and the file itself last; a value or an array (of tables too, ``[[vehicles]]``)
    replaces the one below it whole.

    Parameters
    ----------
    doc : dict
        The file as parsed (:func:`parse_document`); not changed.
    path : Path
        Where it is (its bases are found beside it; its name starts the error messages).
    _chain : tuple of Path
        The files being composed above this one (a cycle check); callers leave it empty.

    Returns
    -------
    dict
        The composed document, without ``base`` (`doc` itself when it names none).

    Raises
    ------
    ScenarioError
        A base that is not a file beside it, a cycle, more than ``MAX_BASE_DEPTH`` files deep, a section the
        base does not have, or a malformed ``base``; or a base file that cannot be parsed.
    """
    if "base" not in doc:
        return dict(doc)
    own = {k: v for k, v in doc.items() if k != "base"}
    here = path.resolve()
    chain = _chain + (here,)
    if len(chain) > MAX_BASE_DEPTH:
        raise ScenarioError(f"{path.name}: base: nested more than {MAX_BASE_DEPTH} files deep")
    out: dict[str, Any] = {}
    for name, sections in _base_entries(doc["base"], path.name):
        file = here.parent / name
        if file.resolve() in chain:
            raise ScenarioError(f"{path.name}: base: {name!r} is this file or one it is based on (a cycle)")
        if not file.is_file():
            raise ScenarioError(f"{path.name}: base: {name!r} is not a file next to it")
        below = compose(parse_document(file), file, chain)
        if sections is not None:
            missing = [s for s in sections if s not in below]
            if missing:
                raise ScenarioError(f"{path.name}: base: {name!r} has no section {missing[0]!r}; it has: "
                                    f"{', '.join(below)}")
            below = {s: below[s] for s in sections}
        out = _merged(out, below)
    return _merged(out, own)


def _base_entries(value: Any, source: str) -> list[tuple[str, list[str] | None]]:
    """``base`` as (file name, sections or None for all) pairs; a malformed one is a ScenarioError."""
    usage = ('base must be a file name, or a list of file names and { file = "...", sections = [...] } tables, '
             f"got {_kind(value)} {value!r}")
    entries = value if isinstance(value, list) else [value]
    if not entries:
        raise ScenarioError(f"{source}: {usage}")
    out: list[tuple[str, list[str] | None]] = []
    for entry in entries:
        if isinstance(entry, str) and entry:
            out.append((entry, None))
            continue
        if not isinstance(entry, Mapping) or set(entry) - {"file", "sections"} or not isinstance(entry.get("file"), str):
            raise ScenarioError(f"{source}: {usage}")
        sections = entry.get("sections")
        if sections is not None and (not isinstance(sections, list) or not sections
                                     or not all(isinstance(s, str) for s in sections)):
            raise ScenarioError(f"{source}: base: sections of {entry['file']!r} must be a list of section names")
        out.append((entry["file"], sections))
    return out


def _merged(below: Mapping[str, Any], above: Mapping[str, Any]) -> dict[str, Any]:
    """`above` over `below`: tables key by key, anything else replaced."""
    out: dict[str, Any] = _deep_copy(below)
    for key, value in above.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merged(out[key], value)
        else:
            out[key] = _deep_copy(value)
    return out


def source_files(path: Path, data: bytes) -> tuple[tuple[str, bytes], ...]:
    """The file `path` and every base it names, transitively, with their bytes: what a cache of the composed
    scenario must be keyed on.

    Parameters
    ----------
    path : Path
        The scenario file.
    data : bytes
        Its content, already read.

    Returns
    -------
    tuple of (str, bytes)
        (resolved path, content) of the file first, then of each base found; unreadable or malformed bases are
        left out, for :func:`load_document` to report.
    """
    seen: list[tuple[str, bytes]] = []

    def visit(file: Path, content: bytes | None, depth: int) -> None:
        key = str(file.resolve())
        if any(k == key for k, _ in seen) or depth > MAX_BASE_DEPTH:
            return
        if content is None:
            try:
                content = file.read_bytes()
            except OSError:
                return
        seen.append((key, content))
        for name in _named_bases(key, content):
            visit(file.parent / name, None, depth + 1)

    visit(path, data, 0)
    return tuple(seen)


@functools.lru_cache(maxsize=64)
def _named_bases(path: str, data: bytes) -> tuple[str, ...]:
    """The file names in ``base`` of the file `path` whose content is `data` (parsed once per content)."""
    try:
        entries = _base_entries(tomllib.loads(data.decode("utf-8"))["base"], Path(path).name)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, KeyError, ScenarioError, RecursionError):
        return ()
    return tuple(name for name, _ in entries)


def apply_overrides(doc: Mapping[str, Any], overrides: Mapping[str, Any] | None,
                    source: str = "overrides") -> dict[str, Any]:
    """Return a copy of `doc` with each ``"section.field": value`` of `overrides` set (paths checked later).

    Parameters
    ----------
    doc : dict
        A scenario document (nested dicts); not changed.
    overrides : dict, optional
        ``{"plant.mass": 1.2, ...}``: values by dotted path. An entry number such as ``vehicles.1.delay`` stays
        a key (:func:`fill` resolves it).
    source : str
        What the overrides are, to start the error messages.

    Returns
    -------
    dict
        The new document.

    Raises
    ------
    ScenarioError
        `overrides` not a dict, a key that is not a dotted path, or a path through a value.
    """
    out: dict[str, Any] = _deep_copy(doc)
    for dotted, value in as_overrides(overrides, source).items():
        if not isinstance(dotted, str) or not dotted or any(not part for part in dotted.split(".")):
            raise ScenarioError(f"{source}: {dotted!r} is not a dotted path such as 'plant.mass'")
        *parents, leaf = dotted.split(".")
        table = out
        for i, part in enumerate(parents):
            nxt = table.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(f"{source}: {'.'.join(parents[: i + 1])} is a value, not a section")
            table = nxt
        table[leaf] = value  # an entry number such as vehicles.1.delay stays a key; fill() resolves it
    return out


def as_overrides(overrides: Any, source: str = "overrides") -> Mapping[str, Any]:
    """`overrides` itself if it is a dict (None: an empty one); anything else is a ScenarioError.

    Parameters
    ----------
    overrides : Mapping or None
        The value to check.
    source : str
        What it is, to start the error message.

    Returns
    -------
    Mapping
        `overrides`, or an empty dict for None.

    Raises
    ------
    ScenarioError
        `overrides` is neither a mapping nor None.
    """
    if overrides is None:
        return {}
    if not isinstance(overrides, Mapping):
        raise ScenarioError(f"{source}: must be a dict of dotted paths to values, got {_kind(overrides)}")
    return overrides


def toml_value(text: str) -> Any:
    """A value as the command line gives it, read as a TOML value (number, true/false, list, quoted string).

    Parameters
    ----------
    text : str
        The value's text, e.g. ``"1.2"``, ``"false"``, ``"[0.1, 0.2]"``, ``'"smith"'``.

    Returns
    -------
    Any
        The value.

    Raises
    ------
    tomllib.TOMLDecodeError
        `text` is not a TOML value.
    """
    return tomllib.loads(f"v = {text.strip()}")["v"]


def parse_set(items: list[str] | None) -> dict[str, Any]:
    """``["plant.mass=1.2", "control.eso=false"]`` (the CLI's ``--set``) as overrides; values are TOML values.

    Parameters
    ----------
    items : list of str, optional
        ``path=value`` items.

    Returns
    -------
    dict
        Values by dotted path.

    Raises
    ------
    ScenarioError
        An item without ``=`` or a path, or a value that is not a TOML value.
    """
    overrides: dict[str, Any] = {}
    for item in items or []:
        path, sep, text = item.partition("=")
        if not sep or not path.strip():
            raise ScenarioError(f"--set {item!r}: expected path=value, e.g. plant.mass=1.2")
        try:
            value = toml_value(text)
        except tomllib.TOMLDecodeError:
            raise ScenarioError(
                f"--set {item!r}: {text.strip()!r} is not a number, true/false, a list or a quoted string"
            ) from None
        overrides[path.strip()] = value
    return overrides


def fill(target: Any, doc: Mapping[str, Any], source: str, path: str = "") -> Any:
    """Set the fields of the compiled struct `target` from the nested dict `doc`, checking names and types.

    Parameters
    ----------
    target : compiled struct
        E.g. a ``_core.TrackingScenario``; changed in place.
    doc : Mapping
        Values by field, sections as nested mappings; an array of tables as a list of tables, or as a table
        keyed by entry numbers (``{"1": {"delay": 0.2}}``) that changes those entries.
    source : str
        What `doc` is, to start the error messages.
    path : str
        The dotted path of `target` in the scenario ("" at the top).

    Returns
    -------
    compiled struct
        `target`.

    Raises
    ------
    ScenarioError
        An unknown key, a wrong type, or a value the field cannot hold (ranges are checked by ``validate``).
    """
    cls: type = type(target)  # annotated: mypy takes a bare type(...) for unhashable (functools.lru_cache)
    for key, value in doc.items():
        dotted = f"{path}.{key}" if path else key
        if key not in _class_fields(cls):
            raise ScenarioError(f"{source}: {dotted}: unknown key; known here: {', '.join(_fields(target))}")
        current = getattr(target, key)
        if isinstance(current, list) and current and _is_section(current[0]):  # an array of tables
            setattr(target, key, _filled_entries(current, value, source, dotted, key))
            continue
        if _is_section(current):
            if not isinstance(value, Mapping):
                raise ScenarioError(f"{source}: {dotted} is a section; expected a table, got {_kind(value)}")
            fill(current, value, source, dotted)
            setattr(target, key, current)
            continue
        _store(target, key, _converted(current, value, source, dotted), source, dotted)
    return target


def _store(target: Any, key: str, value: Any, source: str, dotted: str) -> None:
    """``setattr`` for a compiled field; a value it cannot hold (an integer beyond its C++ type, rows of the
    wrong length) is a ScenarioError naming the path and what the field takes (its documentation)."""
    try:
        setattr(target, key, value)
    except (TypeError, OverflowError, ValueError):
        expected = (getattr(type(target), key).__doc__ or "").strip().splitlines()
        raise ScenarioError(
            f"{source}: {dotted} = {value!r} cannot be held by this field" + (f": {expected[0]}" if expected else "")
        ) from None


def _filled_entries(current: list[Any], value: Any, source: str, dotted: str, key: str) -> list[Any]:
    """A new list for an array of tables: a list of tables replaces it; a table keyed by entry numbers
    (``{"1": {"delay": 0.2}}``, from the override ``vehicles.1.delay``) changes those entries."""
    element = type(current[0])
    if isinstance(value, list) and all(isinstance(v, Mapping) for v in value):
        return [fill(element(), v, source, f"{dotted}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        entries = list(current)
        for k, v in value.items():
            if not k.isdigit() or int(k) >= len(entries):
                raise ScenarioError(f"{source}: {dotted}.{k}: no such entry (there are {len(entries)}, "
                                    f"numbered from 0)")
            if not isinstance(v, Mapping):
                raise ScenarioError(f"{source}: {dotted}.{k} is an entry; expected a table")
            entries[int(k)] = fill(entries[int(k)], v, source, f"{dotted}[{k}]")  # the getter gave copies
        return entries
    raise ScenarioError(f"{source}: {dotted} must be an array of tables ([[{key}]] entries)")


def build(core_type: type, doc: Mapping[str, Any], source: str) -> Any:
    """A validated instance of `core_type` (e.g. ``_core.TrackingScenario``) from the scenario dict.

    Parameters
    ----------
    core_type : type
        The compiled scenario's class.
    doc : Mapping
        The scenario document (:func:`load_document`).
    source : str
        What `doc` is (a file name), to start the error messages.

    Returns
    -------
    compiled scenario
        A new instance, filled and validated.

    Raises
    ------
    ScenarioError
        As :func:`fill`, or the scenario's ``validate()`` finds a field out of range.
    """
    obj = fill(core_type(), doc, source)
    problem = obj.validate()
    if problem is not None:
        field, message = problem
        raise ScenarioError(f"{source}: {field} {message}")
    return obj


def to_plain(obj: Any) -> Any:
    """The compiled struct as nested dicts of plain Python values (the scenario as it was run).

    Parameters
    ----------
    obj : Any
        A compiled struct, an array, a list or tuple, or a plain value.

    Returns
    -------
    Any
        A struct as a dict of its fields, an array or tuple as a list, each converted; a plain value as it is.
    """
    if _is_section(obj):
        return {name: to_plain(getattr(obj, name)) for name in _fields(obj)}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (list, tuple)):
        return [to_plain(v) for v in obj]
    return obj


def _fields(obj: Any) -> list[str]:
    """The data fields of a compiled struct: its read-write properties (methods are not fields)."""
    cls: type = type(obj)
    return _class_fields(cls)


@functools.lru_cache(maxsize=None)
def _class_fields(cls: type) -> list[str]:
    return [n for n in dir(cls) if not n.startswith("_") and isinstance(getattr(cls, n), property)]


def _is_section(value: Any) -> bool:
    return type(value).__module__.endswith("_core")


def _kind(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list"}.get(
        type(value), type(value).__name__
    )


#: Text fields that also take a boolean: what each boolean stands for, and every value allowed
#: (``formation.predictor``: the paper's switch of eq 10-12, true = "paper", false = "none").
BOOLEAN_CHOICES = {"formation.predictor": {True: "paper", False: "none"}}
BOOLEAN_CHOICES_ALLOWED = {"formation.predictor": "paper, none, smith, true (paper), false (none)"}


def _converted(current: Any, value: Any, source: str, dotted: str) -> Any:
    if isinstance(current, str):
        if isinstance(value, bool) and dotted in BOOLEAN_CHOICES:
            return BOOLEAN_CHOICES[dotted][value]
        if not isinstance(value, str) and dotted in BOOLEAN_CHOICES:
            raise ScenarioError(f"{source}: {dotted} must be one of: {BOOLEAN_CHOICES_ALLOWED[dotted]}; got "
                                f"{_kind(value)} {value!r}")
        if not isinstance(value, str):
            raise ScenarioError(f"{source}: {dotted} must be a string, got {_kind(value)} {value!r}")
        return value
    if isinstance(current, list):  # a list of numbers, or of rows of numbers
        if not isinstance(value, list) or not all(_is_number_or_row(v) for v in value):
            raise ScenarioError(f"{source}: {dotted} must be a list of numbers (or of rows of numbers), got {value!r}")
        return value
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ScenarioError(f"{source}: {dotted} must be true or false, got {_kind(value)} {value!r}")
        return value
    if isinstance(current, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{source}: {dotted} must be an integer, got {_kind(value)} {value!r}")
        return value
    if isinstance(current, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{source}: {dotted} must be a number, got {_kind(value)} {value!r}")
        if isinstance(value, int) and abs(value) > sys.float_info.max:
            raise ScenarioError(f"{source}: {dotted} = {value} is beyond the largest double (about 1.8e308)")
        return float(value)
    if isinstance(current, np.ndarray):
        n = current.size
        if (
            not isinstance(value, (list, tuple, np.ndarray))
            or len(value) != n
            or any(isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) for v in value)
        ):
            raise ScenarioError(f"{source}: {dotted} must be a list of {n} numbers, got {value!r}")
        return np.asarray(value, dtype=float)
    raise ScenarioError(f"{source}: {dotted}: cannot set a field of type {type(current).__name__}")


def _is_number_or_row(v: Any) -> bool:
    def number(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    return number(v) or (isinstance(v, list) and all(number(x) for x in v))


def _deep_copy(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _deep_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_deep_copy(v) for v in value]
    return value
