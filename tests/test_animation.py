"""Animations (quadform.animation, ``quadform animate``, ``--animate``): the files and their frame counts, the
roles after a leader failure, the rotor layout against the plant, the timing options and the bad-input lines.

The frame rule (quadform.animation.frame_times): frames at ``t0 + j * frame_period`` for
``j = 0 .. floor((t_end - t0) / frame_period)`` (1e-9 tolerance), so a run of duration D recorded from 0 has
``floor(D / frame_period) + 1`` frames: 2 s at 0.1 s per frame -> 21.
"""

import math
import shutil
import subprocess
import sys

import numpy as np
import pytest
import quadform
from PIL import Image
from quadform import animation, cli
from quadform.animation import (
    ROTOR_BODY,
    check_options,
    frame_roles,
    frame_rows,
    frame_times,
    load_series,
    role_colours,
    rotation,
    rotor_positions,
)
from quadform.reference.plant import mixing_matrix, plant_derivative, plant_params


@pytest.fixture(scope="module")
def short_formation():
    return quadform.run_formation("tuned", overrides={"sim.duration": 2.0})


@pytest.fixture(scope="module")
def failure_run():
    return quadform.run_formation("tuned", leader_failure_at=1.0, overrides={"sim.duration": 2.0})


def gif_frames(path):
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames, im.info.get("duration"), im.size


# ------------------------------------------------------------------------------------------- files, frames

def test_a_formation_run_becomes_a_gif_of_21_frames(short_formation, tmp_path):
    out = tmp_path / "sim2.gif"
    info = animation.animate(short_formation, out)  # defaults: one frame per 0.1 s at 10 fps, real time
    assert out.is_file() and out.stat().st_size > 10_000
    frames, duration, size = gif_frames(out)
    assert frames == info["frames"] == 21  # floor(2.0 / 0.1) + 1
    assert duration == 100 and size == (512, 416)
    assert info["fps"] == 10 and info["speed"] == 1 and info["frame_period"] == 0.1


def test_a_tracking_run_becomes_a_gif_at_the_speed_asked(tmp_path):
    r = quadform.run_tracking("tuned", overrides={"sim.duration": 1.5})
    out = tmp_path / "sim1.gif"
    info = animation.animate(r, out, frame_period=0.25, speed=2.5)  # fps = 2.5 / 0.25 = 10
    frames, duration, _ = gif_frames(out)
    assert frames == info["frames"] == 7  # floor(1.5 / 0.25) + 1
    assert duration == 100 and info["fps"] == pytest.approx(10.0)


def test_the_frame_rule():
    t = 0.01 * np.arange(206)  # 0 .. 2.05 s at h = 0.01
    assert frame_times(t, 0.1).size == 21  # 2.05 s: the last frame is at 2.0 s
    assert frame_times(t[:201], 0.1).size == 21 and frame_times(t[:201], 0.3).size == 7  # 2.0 s: 0 .. 1.8
    assert frame_times(t[:201], 5.0).size == 1
    # each frame shows the last recorded row at or before its time (here a record every 7th step)
    sparse = t[::7]
    rows = frame_rows(sparse, frame_times(sparse, 0.1))
    assert np.all(sparse[rows] <= frame_times(sparse, 0.1) + 1e-9)
    assert np.all(np.diff(rows) >= 0) and rows[0] == 0 and sparse[rows[10]] == pytest.approx(0.98)


def test_the_out_series_of_the_cli_is_animated(tmp_path, capsys):
    assert cli.main(["formation", "--preset", "tuned", "--set", "sim.duration=2", "--leader-failure-at", "1",
                     "--out", str(tmp_path)]) == 0
    npz = tmp_path / "formation_tuned.npz"
    with np.load(npz) as z:  # the old keys are kept, the animation's added
        assert {"t", "state", "reference", "lam", "lam_ref", "leader"} <= set(z.files)
        assert {"kind", "scenario", "failsafe", "preset", "note", "diverged_at"} <= set(z.files)
    s = load_series(npz)
    assert s.kind == "formation" and s.schedule == [0.0, 15.0, 30.0] and s.arm_length == 0.24
    assert s.leader[0] == 0 and s.leader[-1] == 1 and s.failsafe.shape == (201, 3)
    gif = tmp_path / "a.gif"
    capsys.readouterr()
    assert cli.main(["animate", str(npz), "--out", str(gif), "--frame-period", "0.2"]) == 0
    assert gif_frames(gif)[:2] == (11, 200)  # one frame per 0.2 s at 5 fps: real time
    assert f"wrote {gif}: 11 frames" in capsys.readouterr().err


def test_a_time_series_written_before_the_animation_keys_still_loads(short_formation, tmp_path):
    old = tmp_path / "old.npz"
    r = short_formation
    np.savez_compressed(old, t=r.t, state=r.state, measured=r.measured, reference=r.reference, control=r.control,
                        rotor_speed=r.rotor_speed, lam=r.lam, lam_ref=r.lam_ref, leader=r.leader)
    s = load_series(old)
    assert s.kind == "formation" and s.failsafe is None and s.schedule == [] and s.arm_length == 0.24
    info = animation.animate(old, tmp_path / "old.gif", frame_period=0.5)
    assert gif_frames(tmp_path / "old.gif")[0] == info["frames"] == 5


def test_tracking_and_formation_animate_the_run_just_made(tmp_path, capsys):
    gif = tmp_path / "run.gif"
    assert cli.main(["tracking", "--set", "sim.duration=1", "--animate", str(gif), "--frame-period", "0.25"]) == 0
    assert gif_frames(gif)[0] == 5
    gif = tmp_path / "sim2.gif"
    assert cli.main(["formation", "--preset", "tuned", "--set", "sim.duration=1", "--animate", str(gif),
                     "--fps", "4", "--speed", "2"]) == 0  # frame period 0.5 s
    assert gif_frames(gif)[:2] == (3, 250)


# -------------------------------------------------------------------------------------------------- roles

def test_after_a_leader_failure_the_new_leader_is_marked_and_the_old_greyed(failure_run):
    r = failure_run
    assert r.failed_leader == 1 and r.new_leader == 2
    before = int(np.searchsorted(r.t, 0.5))
    after = int(np.searchsorted(r.t, 1.5))
    assert frame_roles(r.leader, before, 3) == ["leader", "follower", "follower"]
    assert frame_roles(r.leader, after, 3) == ["failed", "leader", "follower"]
    assert role_colours(frame_roles(r.leader, before, 3)) == ["tab:red", "tab:blue", "tab:green"]
    assert role_colours(frame_roles(r.leader, after, 3)) == ["0.6", "tab:red", "tab:green"]
    # a synthetic record with two failures in turn: each earlier leader stays failed
    leader = np.array([0, 0, 1, 1, 2, 2])
    assert frame_roles(leader, 5, 4) == ["failed", "failed", "leader", "follower"]


# --------------------------------------------------------------------------------------------- geometry

def test_the_rotation_is_the_plants():
    # R's third column is the direction eq 5 accelerates the vehicle in (the reference plant, gusts off)
    params = plant_params({"mass": 1.0, "arm_length": 0.24, "thrust_coefficient": 5.5e-5,
                           "drag_torque_coefficient": 1.1e-6, "inertia_x": 8e-3, "inertia_y": 8e-3,
                           "inertia_z": 1.4e-2, "gravity": 9.81})
    for phi, theta, psi in [(0.3, -0.2, 1.1), (math.pi / 2, 0.0, 0.0), (0.0, 0.7, -2.0)]:
        state = np.zeros(12)
        state[6:9] = phi, theta, psi
        accel = plant_derivative(state, [10.0, 0, 0, 0], 0.0, params, disturbance=np.zeros(3))[3:6]
        accel[2] += 9.81
        assert np.allclose(rotation(phi, theta, psi)[:, 2], accel / 10.0)
        assert np.allclose(rotation(phi, theta, psi) @ rotation(phi, theta, psi).T, np.eye(3))


def test_the_rotors_are_where_the_attitude_and_eq_6_put_them():
    arm, p = 0.24, np.array([1.0, 2.0, 3.0])
    level = rotor_positions(p, (0.0, 0.0, 0.0), arm)
    assert np.allclose(level[3], p + [0, arm, 0]) and np.allclose(level[2], p + [arm, 0, 0])
    # a 90 deg roll (phi = pi/2, R_x: body y -> earth +z) puts the +y arm (rotor 4) straight up, -y down
    rolled = rotor_positions(p, (math.pi / 2, 0.0, 0.0), arm)
    assert np.allclose(rolled[3], p + [0, 0, arm]) and np.allclose(rolled[1], p + [0, 0, -arm])
    assert np.allclose(rolled[[0, 2]], level[[0, 2]])  # the x arm does not move
    # a 90 deg pitch (R_y: body x -> earth -z) puts the nose (rotor 3, +x) down; a 90 deg yaw turns it to +y
    assert np.allclose(rotor_positions(p, (0.0, math.pi / 2, 0.0), arm)[2], p + [0, 0, -arm])
    assert np.allclose(rotor_positions(p, (0.0, 0.0, math.pi / 2), arm)[2], p + [0, arm, 0])
    # eq 6: rotor i's roll and pitch torques are r_i x (0, 0, kT w_i^2), the columns of the mixing matrix
    kT = 5.5e-5
    M = mixing_matrix({"kT": kT, "kd": 1.1e-6, "l": arm})
    for i in range(4):
        torque = np.cross(arm * ROTOR_BODY[i], [0.0, 0.0, kT])
        assert np.allclose(torque[:2], M[1:3, i]), i


# ----------------------------------------------------------------------------------------------- options

def test_the_timing_options_any_two_set_the_third():
    gif = "x.gif"
    assert check_options(gif)[1:] == (10.0, 1.0, 0.1)
    assert check_options(gif, frame_period=0.2)[1:] == (5.0, 1.0, 0.2)
    assert check_options(gif, speed=3.0)[1:] == pytest.approx((30.0, 3.0, 0.1))
    assert check_options(gif, fps=20)[1:] == pytest.approx((20.0, 2.0, 0.1))
    assert check_options(gif, fps=10, speed=5)[1:] == pytest.approx((10.0, 5.0, 0.5))
    assert check_options(gif, fps=10, speed=2, frame_period=0.2)[1:] == (10.0, 2.0, 0.2)
    with pytest.raises(quadform.ScenarioError, match="disagree"):
        check_options(gif, fps=10, speed=1, frame_period=0.2)
    with pytest.raises(quadform.ScenarioError, match=r"fps = 100 is out of range for a GIF: allowed \(0, 50\]"):
        check_options(gif, speed=10)
    with pytest.raises(ValueError, match="trail = -1 is out of range"):
        animation.animate(quadform.run_tracking("tuned", overrides={"sim.duration": 0.1}), "x.gif", trail=-1)


def _write_bad_files(tmp_path):
    (tmp_path / "other.npz").write_bytes(b"")
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    (tmp_path / "text.npz").write_text("not an archive")
    np.savez(tmp_path / "ragged.npz", t=np.arange(5.0), state=np.zeros((4, 12)), reference=np.zeros((4, 12)))


@pytest.mark.parametrize("args, line", [
    (["animate", "{d}/missing.npz", "--out", "a.gif"],
     "RESULT {d}/missing.npz: no such file: allowed a .npz written by quadform tracking --out or quadform "
     "formation --out"),
    (["animate", "{d}/other.npz", "--out", "a.gif"], "RESULT {d}/other.npz is not a quadform time series"),
    (["animate", "{d}/text.npz", "--out", "a.gif"], "RESULT {d}/text.npz is not a quadform time series"),
    (["animate", "{d}/ragged.npz", "--out", "a.gif"], "RESULT {d}/ragged.npz is not a quadform time series"),
    (["animate", "{d}/other.npz", "--out", "a.avi"], "--out a.avi: unsupported suffix '.avi': allowed .gif, .mp4"),
    (["animate", "{d}/other.npz", "--out", "a"], "--out a: unsupported suffix '(none)': allowed .gif, .mp4"),
    (["animate", "{d}/other.npz", "--out", "a.gif", "--fps", "0"],
     "--fps 0 is out of range: allowed a finite number > 0"),
    (["animate", "{d}/other.npz", "--out", "a.gif", "--speed", "-2"],
     "--speed -2 is out of range: allowed a finite number > 0"),
    (["animate", "{d}/other.npz", "--out", "a.gif", "--frame-period", "0"],
     "--frame-period 0 is out of range: allowed a finite number > 0"),
    (["animate", "{d}/other.npz", "--out", "a.gif", "--frame-period", "nan"],
     "--frame-period nan is out of range: allowed a finite number > 0"),
    (["animate", "{d}/other.npz", "--out", "a.gif", "--fps", "ten"],
     "--fps ten is not a number: allowed a finite number > 0"),
    (["formation", "--animate", "a.gif", "--fps", "60"],
     "--fps 60 is out of range for a GIF: allowed (0, 50] frames per second"),
    (["tracking", "--animate", "a.png"], "--animate a.png: unsupported suffix '.png': allowed .gif, .mp4"),
])
def test_bad_input_is_one_line_naming_the_option(args, line, tmp_path, capsys):
    _write_bad_files(tmp_path)
    args = [a.format(d=tmp_path) for a in args]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("quadform: error: " + line.format(d=tmp_path)), err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "a.gif").exists()


def test_bad_input_has_no_traceback_in_a_real_process(tmp_path):
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "animate", str(tmp_path / "none.npz"), "--out",
                        str(tmp_path / "a.gif")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_an_mp4_without_ffmpeg_is_one_line(monkeypatch, capsys, short_formation, tmp_path):
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None)
    assert cli.main(["formation", "--set", "sim.duration=1", "--animate", "x.mp4"]) == 2
    assert capsys.readouterr().err == ("quadform: error: --animate x.mp4 needs ffmpeg, which is not installed; "
                                       "write a .gif\n")
    assert cli.main(["animate", "r.npz", "--out", "x.mp4"]) == 2
    assert capsys.readouterr().err == ("quadform: error: --out x.mp4 needs ffmpeg, which is not installed; "
                                       "write a .gif\n")
    with pytest.raises(quadform.ScenarioError, match="out = x.mp4 needs ffmpeg, which is not installed"):
        animation.animate(short_formation, "x.mp4")
    # with ffmpeg on the PATH the same options pass the check
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: "/usr/bin/ffmpeg")
    assert check_options("x.mp4", fps=25)[1:] == pytest.approx((25.0, 2.5, 0.1))


def test_a_batch_result_without_arrays_is_refused(tmp_path):
    r = quadform.run_batch("tracking", "tuned", [{"sim.duration": 0.5}], keep_arrays=False)[0]
    with pytest.raises(quadform.ScenarioError, match="no time series"):
        animation.animate(r, tmp_path / "x.gif")
