"""Animations of a run: each vehicle as its X frame with four rotor discs at its true attitude, in 3D.

``animate(result_or_npz, out)`` renders a :class:`~quadform.api.TrackingResult` (Simulation 1), a
:class:`~quadform.api.FormationResult` (Simulation 2), or the time series that ``quadform tracking --out`` /
``quadform formation --out`` write (``tracking_*.npz``, ``formation_*.npz``) to a GIF (matplotlib's
PillowWriter: Pillow only, no system tool) or an MP4 (FFMpegWriter, when ``ffmpeg`` is on the PATH).

What a frame shows
------------------
* every vehicle as the two arms of its X and its four rotor discs, rotated by its true attitude
  ``R = R_z(psi) R_y(theta) R_x(phi)`` (body to earth, z up; :func:`quadform.reference.rigid_body.
  euler_rotation_matrix`, whose third column is eq 5's thrust direction). The rotors sit where eq 6's mixing
  puts them (docs/algorithm.md section 2): ``tau_phi = l kT (w4^2 - w2^2)`` puts rotor 4 on the body's +y
  arm and rotor 2 on -y, ``tau_theta = l kT (w1^2 - w3^2)`` rotor 1 on -x and rotor 3 on +x (a lifting
  rotor at ``r`` gives the torque ``r x (0, 0, T)``). Rotor 3, the nose (+x, the heading psi), is drawn
  thicker;
* the arms are ``plant.arm_length`` long, **scaled up for visibility** when that is small against the view
  (by default so that an arm is 4 % of the view's largest side; the factor is printed at the top);
* a trail of each vehicle's last ``trail`` seconds, fading out;
* Simulation 2: dashed links from the current leader to each follower, each vehicle's position reference
  as a small ``x``, the leader in red; after a leader failure the new leader is red and the failed vehicle
  grey (it keeps its trail but loses its links and reference); a vehicle held by its link failsafe is
  labelled so;
* at the top: the simulated time, the formation interval (Simulation 2), the speed-up and the leader;
* axes in metres with equal scale, fixed to the whole run (:func:`view_bounds`).

Timing: frames are taken every ``frame_period`` simulated seconds and played at ``fps`` frames per second, so
the speed-up is ``speed = fps * frame_period`` (1: real time). Any two of the three set the third; with none
set, one frame per 0.1 s at 10 fps (real time). The frames are at ``t0 + j * frame_period`` for
``j = 0 .. floor((t_end - t0) / frame_period)`` (a 1e-9 tolerance on the quotient), each showing the last
recorded row at or before its time: a 2 s run at 0.1 s per frame has 21 frames.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Protocol, Sequence, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .scenarios import ScenarioError

if TYPE_CHECKING:
    import subprocess

    from matplotlib.animation import AbstractMovieWriter
    from matplotlib.transforms import BboxBase

SUFFIXES = (".gif", ".mp4")
GIF_FPS_MAX = 50.0  #: a GIF's frame delay is in hundredths of a second, and viewers slow down shorter ones
DEFAULT_SPEED, DEFAULT_FRAME_PERIOD = 1.0, 0.1  #: real time, one frame per 0.1 s: 10 fps
LEADER_COLOUR = "tab:red"
FAILED_COLOUR = "0.6"
TRACKING_COLOUR = "tab:blue"
FOLLOWER_COLOURS = ("tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive",
                    "tab:cyan")
ELEVATION, AZIMUTH = 25.0, -25.0  #: [deg] the camera
ZOOM = 1.05
ARM_FRACTION = 0.04  #: the drawn arm's length as a fraction of the view's side, unless it is longer already


#: the rotor centres in the body frame, in units of the arm length (rows: rotors 1..4; see the module text)
ROTOR_BODY = np.array([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
NOSE_ROTOR = 2        #: index of rotor 3, on the body's +x arm
DISC_RADIUS = 0.45    #: rotor disc radius, in arm lengths
_DISC_POINTS = 13


# ----------------------------------------------------------------------------------------------------- input

_Floats = NDArray[np.float64]


@dataclass
class Series:
    """What an animation needs of a run, from a result or a time-series file.

    Made by :func:`series_of` and :func:`load_series`; each parameter is an attribute of the same name.

    Parameters
    ----------
    kind : {"tracking", "formation"}
        Simulation 1 or Simulation 2.
    t : ndarray of float, shape (n,)
        [s] time, increasing.
    position : ndarray of float, shape (n, N, 3)
        [m] x y z of each vehicle.
    attitude : ndarray of float, shape (n, N, 3)
        [rad] phi theta psi of each vehicle.
    reference : ndarray of float, shape (n, N, 3)
        [m] each vehicle's position reference.
    leader : ndarray of int, shape (n,)
        0-based index of the leader (0 for Simulation 1).
    failsafe : ndarray of bool, shape (n, N), optional
        True while a vehicle's link failsafe holds it; None when the file does not have it.
    arm_length : float
        [m] ``plant.arm_length``.
    schedule : list of float
        [s] the formation intervals' start times (Simulation 2), empty if unknown.
    preset : str
        The preset's name (or the file's stem), printed on the frames.
    diverged_at : float, optional
        [s] when the run diverged; None: it did not.
    note : str
        Printed after the preset, e.g. "with ESO", "predictor none".
    """

    kind: str
    t: _Floats
    position: _Floats
    attitude: _Floats
    reference: _Floats
    leader: NDArray[np.int_]
    failsafe: NDArray[np.bool_] | None = None
    arm_length: float = 0.24
    schedule: list[float] = field(default_factory=list)
    preset: str = ""
    diverged_at: float | None = None
    note: str = ""  #: e.g. "with ESO", "predictor none"

    @property
    def vehicles(self) -> int:
        """The number of vehicles N."""
        return int(self.position.shape[1])


def series_of(source: Any) -> Series:
    """The :class:`Series` of a TrackingResult, a FormationResult, a Series, or a path to a time-series file.

    Parameters
    ----------
    source : TrackingResult, FormationResult, Series, str or Path
        A run with its arrays, a Series (returned as it is), or the path of a ``.npz`` (:func:`load_series`).

    Returns
    -------
    Series
        What the animation draws.

    Raises
    ------
    ScenarioError
        A result without its time series (``keep_arrays=False``), a file that is not a time series, or
        another kind of `source`.
    """
    from .api import FormationResult, TrackingResult

    if isinstance(source, Series):
        return source
    if isinstance(source, (TrackingResult, FormationResult)):
        t, state, reference = source.t, source.state, source.reference
        formation = isinstance(source, FormationResult)
        leader = source.leader if isinstance(source, FormationResult) else None
        if t is None or state is None or reference is None or (formation and leader is None):
            raise ScenarioError("the result has no time series (a batch run with keep_arrays=False): "
                                "nothing to animate")
        if isinstance(source, FormationResult):
            failsafe, note = source.failsafe, f"predictor {source.predictor}"
        else:
            state, reference = state[:, None, :], reference[:, None, :]
            failsafe, note = None, ("with ESO" if source.eso else "without ESO")
        scenario = source.scenario
        return Series(
            kind="formation" if formation else "tracking", t=np.asarray(t, float),
            position=state[..., 0:3], attitude=state[..., 6:9], reference=reference[..., 0:3],
            leader=np.asarray(leader if leader is not None else np.zeros(t.size), int),
            failsafe=failsafe,
            arm_length=float(scenario["plant"]["arm_length"]),
            schedule=[float(iv["t0"]) for iv in scenario.get("schedule", [])], preset=str(source.preset),
            diverged_at=source.diverged_at, note=note)
    if isinstance(source, (str, Path)):
        return load_series(source, name="result =")
    raise ScenarioError(f"result = {type(source).__name__}: allowed a TrackingResult, a FormationResult or the "
                        f"path of a .npz time series")


def load_series(path: str | Path, name: str = "RESULT") -> Series:
    """Read a time series written by ``quadform tracking --out`` or ``quadform formation --out``.

    Files written before the keys ``kind``, ``scenario``, ``failsafe`` were added still load: a formation if it
    has ``leader``, the arm length 0.24 m (Table 1), no formation intervals, no failsafe labels.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file (arrays ``t``, ``state``, ``reference``; optionally ``kind``, ``scenario``, ``leader``,
        ``failsafe``, ``preset``, ``diverged_at``, ``note``).
    name : str
        Starts the error messages (the CLI's ``RESULT``).

    Returns
    -------
    Series
        The run's time series.

    Raises
    ------
    ScenarioError
        No such file, or not a quadform time series (not an npz, missing or inconsistent arrays).
    """
    path = Path(path)
    what = (f"{name} {path} is not a quadform time series: allowed a .npz written by quadform tracking --out or "
            f"quadform formation --out (arrays t, state, reference)")
    if not path.is_file():
        raise ScenarioError(f"{name} {path}: no such file: allowed a .npz written by quadform tracking --out or "
                            f"quadform formation --out")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception:  # not a zip, not an npz, a pickled array, a truncated file: all the same to the user
        raise ScenarioError(what) from None
    try:
        t = np.asarray(data["t"], float)
        state = np.asarray(data["state"], float)
        reference = np.asarray(data["reference"], float)
    except (KeyError, ValueError, TypeError):
        raise ScenarioError(what) from None
    if state.ndim == 2:
        state, reference = state[:, None, :], reference[:, None, :]
    n = t.size
    if (t.ndim != 1 or n < 1 or state.ndim != 3 or state.shape[0] != n or state.shape[2] != 12
            or reference.shape != state.shape or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0)):
        raise ScenarioError(what)
    kind = str(data["kind"]) if "kind" in data else ("formation" if "leader" in data else "tracking")
    scenario: dict[str, Any] = {}
    if "scenario" in data:
        try:
            scenario = json.loads(str(data["scenario"]))
        except ValueError:
            raise ScenarioError(what) from None
    leader = np.asarray(data["leader"], int) if "leader" in data else np.zeros(n, int)
    failsafe = np.asarray(data["failsafe"], bool) if "failsafe" in data else None
    if leader.shape != (n,) or np.any(leader < 0) or np.any(leader >= state.shape[1]) or (
            failsafe is not None and failsafe.shape != (n, state.shape[1])):
        raise ScenarioError(what)
    diverged_at = float(data["diverged_at"]) if "diverged_at" in data else math.nan
    return Series(
        kind=kind, t=t, position=state[..., 0:3], attitude=state[..., 6:9], reference=reference[..., 0:3],
        leader=leader, failsafe=failsafe,
        arm_length=float(scenario.get("plant", {}).get("arm_length", 0.24)),
        schedule=[float(iv["t0"]) for iv in scenario.get("schedule", [])],
        preset=str(data["preset"]) if "preset" in data else path.stem,
        diverged_at=None if math.isnan(diverged_at) else diverged_at,
        note=str(data["note"]) if "note" in data else "")


# ------------------------------------------------------------------------------------------ options, timing

def _number(value: Any, name: str) -> float | None:
    """`value` as a float (None stays None); anything but a finite number > 0 is a ScenarioError."""
    if value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ScenarioError(f"{name} {value} is not a number: allowed a finite number > 0") from None
    if isinstance(value, bool) or not (x > 0.0 and math.isfinite(x)):
        raise ScenarioError(f"{name} {value} is out of range: allowed a finite number > 0")
    return x


def check_options(out: str | Path, fps: Any = None, speed: Any = None, frame_period: Any = None,
                  names: Mapping[str, str] | None = None) -> tuple[Path, float, float, float]:
    """Check an animation's output and timing before anything is run or drawn.

    Parameters
    ----------
    out : str or Path
        The file to write, ending in ``.gif`` or ``.mp4`` (which needs ``ffmpeg`` on the PATH).
    fps : float, optional
        Frames per second of the file.
    speed : float, optional
        Its speed-up over the simulated time.
    frame_period : float, optional
        [s] simulated time between frames. Any two of `fps`, `speed`, `frame_period` set the third
        (``speed = fps * frame_period``); with none, 0.1 s per frame at 10 fps (module text, "Timing").
    names : dict, optional
        What the caller calls ``out``, ``fps``, ``speed``, ``frame_period`` in the messages (e.g.
        ``--animate``); default ``"out ="`` and so on.

    Returns
    -------
    out : Path
        `out` as a path.
    fps, speed, frame_period : float
        The timing, the missing ones filled in.

    Raises
    ------
    ScenarioError
        Naming the option and what is allowed: an unsupported suffix, an MP4 without ffmpeg, a non-positive
        number, an fps a GIF cannot play, three timings that disagree.
    """
    names = {"out": "out =", "fps": "fps =", "speed": "speed =", "frame_period": "frame_period =", **(names or {})}
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ScenarioError(f"{names['out']} {out}: unsupported suffix {path.suffix or '(none)'!r}: allowed "
                            f"{', '.join(SUFFIXES)}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ScenarioError(f"{names['out']} {out} needs ffmpeg, which is not installed; write a .gif")
    fps, speed, frame_period = (_number(fps, names["fps"]), _number(speed, names["speed"]),
                                _number(frame_period, names["frame_period"]))
    if fps is not None and speed is not None and frame_period is not None:
        if not math.isclose(fps * frame_period, speed, rel_tol=1e-9):
            raise ScenarioError(f"{names['fps']} {fps:g}, {names['speed']} {speed:g} and {names['frame_period']} "
                                f"{frame_period:g} disagree: allowed any two of them (speed = fps x frame period)")
    elif fps is None:
        speed = DEFAULT_SPEED if speed is None else speed
        frame_period = DEFAULT_FRAME_PERIOD if frame_period is None else frame_period
        fps = speed / frame_period
    elif speed is None:
        frame_period = DEFAULT_FRAME_PERIOD if frame_period is None else frame_period
        speed = fps * frame_period
    else:
        frame_period = speed / fps
    if suffix == ".gif" and fps > GIF_FPS_MAX * (1 + 1e-9):
        raise ScenarioError(f"{names['fps']} {fps:g} is out of range for a GIF: allowed (0, {GIF_FPS_MAX:g}] frames "
                            f"per second (speed = fps x frame period: take a longer frame period)")
    return path, fps, speed, frame_period


def frame_times(t: _Floats, frame_period: float) -> NDArray[np.floating[Any]]:
    """The frames' simulated times.

    Parameters
    ----------
    t : ndarray of float, shape (n,)
        [s] the recorded times.
    frame_period : float
        [s] between frames, > 0.

    Returns
    -------
    ndarray of float
        [s] ``t[0] + j * frame_period`` for ``j = 0 .. floor((t[-1] - t[0]) / frame_period)`` (1e-9
        tolerance on the quotient).
    """
    count = int(math.floor((float(t[-1]) - float(t[0])) / frame_period + 1e-9)) + 1
    return float(t[0]) + frame_period * np.arange(count)


def frame_rows(t: _Floats, times: NDArray[np.floating[Any]]) -> NDArray[np.intp]:
    """The row each frame shows: the last recorded row at or before its time (1e-9 s tolerance).

    Parameters
    ----------
    t : ndarray of float, shape (n,)
        [s] the recorded times, increasing.
    times : ndarray of float
        [s] the frames' times (:func:`frame_times`).

    Returns
    -------
    ndarray of int
        One row index in ``0 .. n-1`` per frame.
    """
    return np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, t.size - 1)


# ------------------------------------------------------------------------------------------- roles, geometry

def frame_roles(leader: NDArray[np.integer[Any]], k: int, vehicles: int) -> list[str]:
    """Each vehicle's role at row `k`.

    Parameters
    ----------
    leader : ndarray of int, shape (n,)
        0-based index of the leader at each row.
    k : int
        The row.
    vehicles : int
        N.

    Returns
    -------
    list of str
        Per vehicle, ``"leader"`` (the current leader), ``"failed"`` (a vehicle that led at an earlier row and
        no longer does: a failed leader) or ``"follower"``.
    """
    now = int(leader[k])
    earlier = set(np.unique(leader[: k + 1]).tolist())
    return ["leader" if i == now else "failed" if i in earlier else "follower" for i in range(vehicles)]


def role_colours(roles: list[str], kind: str = "formation") -> list[str]:
    """A colour per vehicle: the leader red, a failed vehicle grey, follower i (0-based) its own colour.

    Parameters
    ----------
    roles : list of str
        Per vehicle, as :func:`frame_roles` gives them.
    kind : {"formation", "tracking"}
        A Simulation-1 vehicle is blue whatever its role.

    Returns
    -------
    list of str
        Matplotlib colours, one per vehicle.
    """
    if kind == "tracking":
        return [TRACKING_COLOUR] * len(roles)
    return [LEADER_COLOUR if r == "leader" else FAILED_COLOUR if r == "failed"
            else FOLLOWER_COLOURS[(i - 1) % len(FOLLOWER_COLOURS)] for i, r in enumerate(roles)]


def rotation(phi: float, theta: float, psi: float) -> _Floats:
    """Body to earth, z up: the project's :func:`~quadform.reference.rigid_body.euler_rotation_matrix`.

    Parameters
    ----------
    phi, theta, psi : float
        [rad] roll, pitch, yaw.

    Returns
    -------
    ndarray of float, shape (3, 3)
        ``R = R_z(psi) R_y(theta) R_x(phi)``.
    """
    from .reference.rigid_body import euler_rotation_matrix

    return euler_rotation_matrix(float(phi), float(theta), float(psi))


def rotor_positions(position: ArrayLike, attitude: Sequence[float] | _Floats, arm: float) -> _Floats:
    """The earth-frame centres of rotors 1..4 of a vehicle.

    Parameters
    ----------
    position : array_like, shape (3,)
        [m] the vehicle's x y z.
    attitude : array_like, shape (3,)
        [rad] its Euler angles phi, theta, psi.
    arm : float
        [m] the arm length.

    Returns
    -------
    ndarray of float, shape (4, 3)
        The rotor centres, rows rotors 1..4 (:data:`ROTOR_BODY`).
    """
    return np.asarray(position, float) + (rotation(*attitude) @ (arm * ROTOR_BODY).T).T


def _body_outline() -> tuple[_Floats, _Floats]:
    """Polylines in arm lengths, NaN-separated: (the two arms and rotors 1, 2, 4), (rotor 3, the nose)."""
    angle = np.linspace(0.0, 2.0 * np.pi, _DISC_POINTS)
    circle = DISC_RADIUS * np.column_stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)])
    gap = np.full((1, 3), np.nan)
    parts = [ROTOR_BODY[[0, 2]], gap, ROTOR_BODY[[1, 3]]]
    for i in range(4):
        if i != NOSE_ROTOR:
            parts += [gap, ROTOR_BODY[i] + circle]
    return np.vstack(parts), ROTOR_BODY[NOSE_ROTOR] + circle


# ----------------------------------------------------------------------------------------------- the view

def _active(series: Series, rows: NDArray[np.integer[Any]]) -> NDArray[np.bool_]:
    """(frames, N) bool: not a failed vehicle at that frame."""
    out = np.ones((rows.size, series.vehicles), bool)
    for j, k in enumerate(rows):
        out[j] = [r != "failed" for r in frame_roles(series.leader, int(k), series.vehicles)]
    return out


def view_bounds(series: Series, rows: NDArray[np.integer[Any]]) -> tuple[_Floats, _Floats]:
    """The view's box [m], fixed for the whole run.

    The 0.5th to 99.5th percentile of the frames' vehicle positions and (active vehicles') references per axis
    (so that the last rows of a diverging run do not shrink everything to a dot; what lies beyond is clipped
    where matplotlib can), with a margin of 8 % of the largest side, every side at least a quarter of the
    largest (a flat run is not drawn flat) and at least 2 m.

    Parameters
    ----------
    series : Series
        The run.
    rows : ndarray of int
        The rows the frames show (:func:`frame_rows`).

    Returns
    -------
    lo, hi : ndarray of float, shape (3,)
        [m] the box's lower and upper corners (-1 and 1 on each axis if no point is finite).
    """
    pos = series.position[rows].reshape(-1, 3)
    active = _active(series, rows)
    ref = series.reference[rows][active].reshape(-1, 3)
    pts = np.concatenate([pos, ref])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.size == 0:
        return -np.ones(3), np.ones(3)
    lo, hi = np.percentile(pts, 0.5, axis=0), np.percentile(pts, 99.5, axis=0)
    largest = max(float(np.max(hi - lo)), 2.0)
    margin = 0.08 * largest
    lo, hi = lo - margin, hi + margin
    side = np.maximum(hi - lo, 0.25 * (largest + 2.0 * margin))
    centre = 0.5 * (lo + hi)
    return centre - 0.5 * side, centre + 0.5 * side


def _clip_kw() -> dict[str, bool]:
    """axlim_clip (matplotlib >= 3.10): what lies outside the box is not drawn over the margins."""
    import inspect

    # mpl_toolkits (part of matplotlib) has no py.typed marker and no stubs: mypy cannot analyse it
    from mpl_toolkits.mplot3d import art3d  # type: ignore[import-untyped]

    return {"axlim_clip": True} if "axlim_clip" in inspect.signature(art3d.Line3D.__init__).parameters else {}


def _interval_text(schedule: list[float], t: float, t_end: float) -> str:
    if not schedule:
        return ""
    j = max(0, int(np.searchsorted(schedule, t + 1e-9, side="right")) - 1)
    end = f"{schedule[j + 1]:g}" if j + 1 < len(schedule) else f"{t_end:g}"
    return f"formation {j + 1} of {len(schedule)} ({schedule[j]:g}-{end} s)"


def _speed_text(speed: float) -> str:
    return "real time" if math.isclose(speed, 1.0, rel_tol=1e-6) else f"x{speed:.3g} speed"


# ------------------------------------------------------------------------------------------------- render

class _AggCanvas(Protocol):
    """What the blitting and the writers use of a FigureCanvasAgg (matplotlib's backend_agg is not annotated)."""

    def draw(self) -> None: ...
    def copy_from_bbox(self, bbox: BboxBase) -> object: ...
    def restore_region(self, region: object) -> None: ...
    def buffer_rgba(self) -> memoryview: ...


def _writer(suffix: str, fps: float, canvas: _AggCanvas) -> AbstractMovieWriter:
    """A matplotlib movie writer whose grab_frame takes the canvas as it is (drawn by blitting, below) rather
    than redrawing the whole figure: PillowWriter for a GIF (each frame quantised to a palette as it comes, a
    third of the memory of the RGB frames PillowWriter keeps until the end; Pillow would quantise them when
    saving anyway), FFMpegWriter (H.264) for an MP4. `canvas` is the figure's own (``fig.canvas``)."""
    from matplotlib.animation import FFMpegWriter, PillowWriter
    from PIL import Image

    class Gif(PillowWriter):
        _frames: list[Image.Image]  # PillowWriter's frames (set by its setup(); private, so not in the stubs)

        def grab_frame(self, **kwargs: Any) -> None:
            # Pillow's stub takes bytes or an array interface; frombuffer reads any buffer (here the canvas's
            # memoryview, without a copy)
            im = Image.frombuffer("RGBA", self.frame_size, canvas.buffer_rgba(),  # type: ignore[arg-type]
                                  "raw", "RGBA", 0, 1)
            self._frames.append(im.convert("RGB").quantize(colors=128, method=Image.Quantize.FASTOCTREE))

    class Mp4(FFMpegWriter):
        _proc: subprocess.Popen[bytes]  # MovieWriter's ffmpeg process (set by its setup(); private, not in the stubs)

        def grab_frame(self, **kwargs: Any) -> None:
            stdin = self._proc.stdin
            if stdin is None:  # never: MovieWriter starts ffmpeg with stdin=PIPE
                raise RuntimeError("ffmpeg has no input pipe")
            stdin.write(bytes(canvas.buffer_rgba()))

    # matplotlib's stubs say fps: int; the writers take any positive number (PillowWriter: a frame lasts
    # 1000 / fps ms; FFMpegWriter passes it as -framerate), and a non-integer fps is allowed here
    if suffix == ".gif":
        return Gif(fps=fps)  # type: ignore[arg-type]
    return Mp4(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])  # type: ignore[arg-type]


class Rendered(TypedDict):
    """What :func:`animate` returns.

    Attributes
    ----------
    path : Path
        The file written.
    frames : int
        Frames in it.
    fps : float
        Frames per second.
    speed : float
        Speed-up over the simulated time (``fps * frame_period``).
    frame_period : float
        [s] simulated time between frames.
    vehicle_scale : float
        The drawn arm over ``plant.arm_length``.
    seconds : float
        [s] the time taken to render and write.
    """

    path: Path
    frames: int
    fps: float
    speed: float
    frame_period: float
    vehicle_scale: float
    seconds: float


def animate(result_or_npz: Any, out: str | Path, fps: float | None = None, speed: float | None = None,
            frame_period: float | None = None, trail: float = 8.0, vehicle_scale: float | None = None,
            dpi: int = 80, size: tuple[float, float] = (6.4, 5.2),
            progress: Callable[[int, int], object] | None = None) -> Rendered:
    """Render a run to ``out`` (``.gif``, or ``.mp4`` with ffmpeg installed); the module text says what a frame
    shows.

    The view is fixed for the whole run (:func:`view_bounds`, equal scale on the three axes), so that the
    axes, panes and ticks are drawn once and each frame redraws only the vehicles, trails, links, references
    and texts (blitting).

    Parameters
    ----------
    result_or_npz : TrackingResult, FormationResult, Series, str or Path
        A run with its arrays, a :class:`Series`, or the path of a ``.npz`` time series.
    out : str or Path
        The file to write, ending in ``.gif`` or ``.mp4``; its folder is created.
    fps : float, optional
        Frames per second of the file. A GIF plays at most 50 fps.
    speed : float, optional
        The file's speed-up over the simulated time.
    frame_period : float, optional
        [s] simulated time between frames. Any two of `fps`, `speed`, `frame_period` set the third,
        ``speed = fps * frame_period`` (module text, "Timing"); defaults: 0.1 s per frame at 10 fps, real time.
    trail : float
        [s] how much of each vehicle's path is drawn behind it (fading), >= 0.
    vehicle_scale : float, optional
        The drawn arm over ``plant.arm_length``; ``None``: so that an arm is 4 % of the view's largest side
        (never below 1). The factor is printed on the frames.
    dpi : int
        The figure's resolution.
    size : tuple of float
        The figure's size in inches (512 x 416 pixels by default at 80 dpi; even numbers of pixels, as H.264
        wants).
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame.

    Returns
    -------
    Rendered
        ``path``, ``frames``, ``fps``, ``speed``, ``frame_period``, ``vehicle_scale``, ``seconds`` (the time
        taken to render and write).

    Raises
    ------
    ScenarioError
        (a ValueError) An unsupported suffix, an MP4 without ffmpeg, bad timing or trail, a result without its
        arrays, a file that is not a time series.

    Examples
    --------
    >>> animate(run_formation("tuned"), "out/formation.gif", speed=2.0)  # doctest: +SKIP
    """
    started = time.perf_counter()
    path, fps, speed, frame_period = check_options(out, fps, speed, frame_period)
    if isinstance(trail, bool) or not isinstance(trail, (int, float)) or not (trail >= 0 and math.isfinite(trail)):
        raise ScenarioError(f"trail = {trail!r} is out of range: allowed a finite number >= 0")
    if vehicle_scale is not None:
        vehicle_scale = _number(vehicle_scale, "vehicle_scale =")
    series = series_of(result_or_npz)

    # mpl_toolkits (part of matplotlib) has no py.typed marker and no stubs: mypy cannot analyse it, and its
    # Axes3D, art3d and their artists are Any to it
    import mpl_toolkits.mplot3d  # type: ignore[import-untyped]  # noqa: F401  (registers the 3d projection)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import to_rgba
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d import Axes3D, art3d

    times = frame_times(series.t, frame_period)
    rows = frame_rows(series.t, times)
    lo, hi = view_bounds(series, rows)
    largest = float(np.max(hi - lo))
    scale = vehicle_scale if vehicle_scale is not None else max(1.0, ARM_FRACTION * largest / series.arm_length)
    arm = series.arm_length * scale
    outline, nose = _body_outline()
    outline, nose = outline * arm, nose * arm
    n_veh = series.vehicles
    formation = series.kind == "formation"
    clip = _clip_kw()
    decimals = max(1, int(math.ceil(-math.log10(frame_period) - 1e-9)))  # every frame's time label differs

    fig = Figure(figsize=size, dpi=dpi, facecolor="white")
    canvas: _AggCanvas = FigureCanvasAgg(fig)  # Agg, on this figure only: no pyplot, no global backend switch
    ax: Axes3D = fig.add_axes((0.0, 0.0, 0.96, 0.88), projection="3d")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    try:  # equal scale: a metre is as long on every axis; zoom (matplotlib >= 3.6) trims the 3D margins
        ax.set_box_aspect(tuple(hi - lo), zoom=ZOOM)
    except TypeError:
        ax.set_box_aspect(tuple(hi - lo))
    for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y"), (ax.zaxis, "z")):
        axis.set_major_locator(MaxNLocator(5))
        axis.set_label_text(f"{name} [m]", fontsize=8)
        axis.labelpad = -2
    ax.tick_params(labelsize=7, pad=0)
    ax.view_init(elev=ELEVATION, azim=AZIMUTH)
    what = "Simulation 2" if formation else "Simulation 1"
    note = f", {series.note}" if series.note else ""
    fig.text(0.5, 0.9, f"{what}, preset '{series.preset}'{note}; vehicles drawn x{scale:.3g} "
             f"(arm {series.arm_length:g} m); trail {trail:g} s", ha="center", va="top", fontsize=7, color="0.3")

    animated = {"animated": True, **clip}
    clock = fig.text(0.5, 0.975, "", ha="center", va="top", fontsize=11, animated=True)
    # the interval, speed-up and leader change a few times a run: drawn into the background when they do
    status = fig.text(0.5, 0.935, "", ha="center", va="top", fontsize=8)
    trails = art3d.Line3DCollection(np.zeros((0, 2, 3)), linewidths=1.8, **animated)
    ax.add_collection3d(trails, autolim=False)
    links = [ax.plot([], [], [], ls="--", lw=0.8, color="0.25", **animated)[0] for _ in range(n_veh)]
    refs = [ax.plot([], [], [], ls="none", marker="x", ms=5, mew=1.2, **animated)[0] for _ in range(n_veh)]
    bodies = [ax.plot([], [], [], lw=1.1, **animated)[0] for _ in range(n_veh)]
    noses = [ax.plot([], [], [], lw=2.2, **animated)[0] for _ in range(n_veh)]
    labels = [ax.text(0.0, 0.0, 0.0, "", fontsize=7, **animated) for _ in range(n_veh)]
    # restore the ranges add_collection3d/plot may have touched
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])

    trail_points = 60  # per vehicle: the trail is drawn through at most this many rows
    if progress is None:
        progress = lambda done, total: None  # noqa: E731

    def update(j: int) -> bool:
        """Set every artist to frame j; True when the background (the status line) has changed."""
        k = int(rows[j])
        t = float(times[j])
        roles = frame_roles(series.leader, k, n_veh) if formation else ["leader"]
        colours = role_colours(roles, series.kind)
        lead = int(series.leader[k])
        first = int(np.searchsorted(series.t, series.t[k] - trail - 1e-9, side="left"))
        idx = np.unique(np.linspace(first, k, min(trail_points, k - first + 1)).round().astype(int))
        segs, cols = [], []
        for i in range(n_veh):
            p, a = series.position[k, i], series.attitude[k, i]
            ok = bool(np.all(np.isfinite(p)) and np.all(np.isfinite(a)))
            if ok:
                R = rotation(*a)
                body, tip = p + outline @ R.T, p + nose @ R.T
            else:
                body = tip = np.full((1, 3), np.nan)
            bodies[i].set_data_3d(body[:, 0], body[:, 1], body[:, 2])
            noses[i].set_data_3d(tip[:, 0], tip[:, 1], tip[:, 2])
            bodies[i].set_color(colours[i])
            noses[i].set_color(colours[i])
            if idx.size > 1:
                trace = series.position[idx, i]
                seg = np.stack([trace[:-1], trace[1:]], axis=1)
                rgba = np.tile(np.array(to_rgba(colours[i])), (seg.shape[0], 1))
                rgba[:, 3] = np.linspace(0.1, 1.0, seg.shape[0])
                segs.append(seg)
                cols.append(rgba)
            failed = roles[i] == "failed"
            r = series.reference[k, i]
            if failed or not np.all(np.isfinite(r)):
                refs[i].set_data_3d([], [], [])
            else:
                refs[i].set_data_3d([r[0]], [r[1]], [r[2]])
                refs[i].set_color(colours[i])
            if formation and roles[i] == "follower" and ok:
                q = series.position[k, lead]
                links[i].set_data_3d([q[0], p[0]], [q[1], p[1]], [q[2], p[2]])
            else:
                links[i].set_data_3d([], [], [])
            if formation:
                held = series.failsafe is not None and bool(series.failsafe[k, i])
                labels[i].set_text(f"{i + 1}" + (" leader" if roles[i] == "leader" else "")
                                   + (" failed" if failed else "") + (" failsafe" if held else ""))
                labels[i].set_color(colours[i])
                if ok:
                    labels[i].set_position_3d((p[0], p[1], p[2] + 1.8 * arm))
        trails.set_segments(np.concatenate(segs) if segs else np.zeros((0, 2, 3)))
        if cols:
            trails.set_color(np.concatenate(cols))
        clock.set_text(f"t = {t:.{decimals}f} s")
        bits = [_interval_text(series.schedule, t, float(series.t[-1]))] if formation and series.schedule else []
        bits.append(_speed_text(speed))
        if formation:
            gone = [str(i + 1) for i, r in enumerate(roles) if r == "failed"]
            bits.append(f"leader: vehicle {lead + 1}" + (f" (vehicle {', '.join(gone)} failed)" if gone else ""))
        if series.diverged_at is not None and t >= series.diverged_at - 1e-9:
            bits.append(f"diverged at {series.diverged_at:g} s")
        text = "   ".join(bits)
        if text != status.get_text():
            status.set_text(text)
            return True
        return False

    dynamic = [trails, *links, *refs, *bodies, *noses, *labels]
    writer = _writer(path.suffix.lower(), fps, canvas)
    path.parent.mkdir(parents=True, exist_ok=True)
    background = None
    with writer.saving(fig, str(path), dpi):
        for j in range(times.size):
            if update(j) or background is None:
                # the static part: axes, panes, grid, ticks, the texts (the animated artists are skipped)
                canvas.draw()
                background = canvas.copy_from_bbox(fig.bbox)
            canvas.restore_region(background)
            trails.do_3d_projection()
            for artist in dynamic:
                ax.draw_artist(artist)
            fig.draw_artist(clock)
            writer.grab_frame()
            progress(j + 1, times.size)
    return {"path": path, "frames": int(times.size), "fps": fps, "speed": speed, "frame_period": frame_period,
            "vehicle_scale": scale, "seconds": time.perf_counter() - started}
