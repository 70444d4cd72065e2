"""Presets, overrides and scenario files: every bad input is a ValueError naming the path and the range."""

import tomllib
from pathlib import Path

import pytest
import quadform
from quadform import scenarios
from quadform.scenarios import load_document, parse_document

PRESETS = Path(quadform.__file__).parent / "presets"


def test_paper_preset_is_table_1_exactly():
    doc = tomllib.loads((PRESETS / "tracking_paper.toml").read_text())
    plant = doc["plant"]
    assert (plant["mass"], plant["arm_length"], plant["thrust_coefficient"], plant["drag_torque_coefficient"]) == (
        1.0, 0.24, 5.5e-5, 1.1e-6)
    assert (plant["inertia_x"], plant["inertia_y"], plant["inertia_z"]) == (8e-3, 8e-3, 1.4e-2)
    td = doc["control"]["td"]
    assert (td["r_xy"], td["r_z"], td["r_xi"], td["r_omega"], td["h0"]) == (0.1, 0.5, 1.0, 2.0, 0.05)
    outer = doc["control"]["outer"]
    assert (outer["k_x1"], outer["k_x2"], outer["k_y1"], outer["k_y2"]) == (3.0, 1.5, 3.0, 1.5)
    assert (outer["alpha"], outer["delta"], outer["beta_01"], outer["beta_02"]) == (0.5, 0.5, 100.0, 300.0)
    inner = doc["control"]["inner"]
    assert (inner["k_phi1"], inner["k_phi2"]) == (3.0, 3.0)
    assert all(inner[k] == 10.0 for k in ("k_theta1", "k_theta2", "k_z1", "k_z2", "k_psi1", "k_psi2"))
    assert (inner["alpha_1"], inner["alpha_2"], inner["delta"]) == (0.5, 0.25, 0.5)
    assert (inner["beta_1"], inner["beta_2"], inner["beta_3"]) == (200.0, 600.0, 2000.0)
    assert doc["sim"]["control_period"] == 0.01
    d = doc["disturbance"]
    assert (d["gust_x"], d["gust_y"], d["gust_z"], d["gust_frequency"]) == (0.1, 0.1, 0.2, 1.0)
    assert doc["reference"] == {"position": [3.0, 2.0, 2.0], "psi_deg": 10.0}


def _leaves(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def _from_another_base(kind, preset, key):
    """`key` of the preset comes from a base other than the same kind's previous preset (a tracking preset's
    [control] under a formation preset)."""
    own = parse_document(PRESETS / f"{kind}_{preset}.toml")
    others = [e for e in own.get("base", []) if isinstance(e, dict)]
    return any(key.split(".")[0] in e.get("sections", []) for e in others)


@pytest.mark.parametrize("kind", ["tracking", "formation"])
@pytest.mark.parametrize("base, preset, mark", [("paper", "tuned", "TUNED"), ("tuned", "robust", "ROBUST")])
def test_every_departure_is_marked(kind, base, preset, mark):
    """Every value of a preset that differs from the one it departs from carries the marker on its line. The
    baselines' sections (control.ladrc, control.pid) are not departures of the paper's controller: their gains
    are the tuning procedure's (tests/test_baselines.py checks them)."""
    before = dict(_leaves(load_document(PRESETS / f"{kind}_{base}.toml")))  # composed with its own bases
    text = (PRESETS / f"{kind}_{preset}.toml").read_text()
    changed = [k for k, v in _leaves(load_document(PRESETS / f"{kind}_{preset}.toml")) if before.get(k) != v
               and not k.startswith(("control.ladrc.", "control.pid."))]
    assert changed, f"the {preset} preset departs from the {base} one somewhere"
    lines = {}
    section = ""
    for line in text.splitlines():
        if line.startswith("["):
            section = line.split("]")[0].strip("[") + "."
        elif "=" in line and not line.lstrip().startswith("#"):
            lines[section + line.split("=")[0].strip()] = line
    # A departure the file does not write itself is one its other base makes (formation_tuned's [control]
    # is tracking_tuned's), and is marked there: each of the preset's bases is checked on its own.
    changed = [k for k in changed if k in lines or not _from_another_base(kind, preset, k)]
    for path in changed:
        assert mark in lines[path], path


@pytest.mark.parametrize(
    "path", ["plant.mass", "plant.arm_length", "plant.thrust_coefficient", "plant.drag_torque_coefficient",
             "plant.inertia_x", "plant.inertia_y", "plant.inertia_z"],
)
def test_plant_fields_by_name(path):
    base = quadform.run_tracking("paper", overrides={"sim.duration": 1.0})
    bumped = quadform.run_tracking("paper", overrides={"sim.duration": 1.0, path: 1.2 * _get(base.scenario, path)})
    assert _get(bumped.scenario, path) == pytest.approx(1.2 * _get(base.scenario, path))
    with pytest.raises(ValueError, match=rf"{path} = -1 is out of range: allowed \(0, inf\)"):
        quadform.run_tracking("paper", overrides={path: -1.0})


def _get(doc, path):
    for part in path.split("."):
        doc = doc[part]
    return doc


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"plant.masss": 1.0}, r"plant\.masss: unknown key; known here: .*mass"),
        ({"nosuch.section": 1.0}, r"nosuch: unknown key"),
        ({"plant.mass": "heavy"}, r"plant\.mass must be a number, got a string"),
        ({"plant.mass": True}, r"plant\.mass must be a number, got a boolean"),
        ({"control.eso": 1}, r"control\.eso must be true or false"),
        ({"sim.plant_substeps": 2.5}, r"sim\.plant_substeps must be an integer"),
        ({"sim.plant_substeps": 0}, r"sim\.plant_substeps = 0 is out of range: allowed \[1, 1000\]"),
        ({"sim.control_period": 0.0}, r"sim\.control_period = 0 is out of range: allowed \(0, 1\]"),
        ({"control.outer.beta_01": -5.0}, r"control\.outer\.beta_01 = -5 is out of range: allowed \(0, inf\)"),
        ({"control.inner.beta_1": 450.0}, r"control\.inner\.beta_1 .*unstable at h = 0\.01"),
        ({"control.td.h0": 0.001}, r"control\.td\.h0 .*allowed \[h, inf\)"),
        ({"control.tilt_max_deg": 95.0}, r"control\.tilt_max_deg = 95 is out of range: allowed \(0, 90\)"),
        ({"plant.gravity": float("inf")}, r"plant\.gravity = inf is out of range"),
        ({"initial.position": [0.0, 1.0]}, r"initial\.position must be a list of 3 numbers"),
        ({"initial.attitude_deg": [85.0, 0.0, 0.0]}, r"initial\.attitude_deg .*\(-80, 80\)"),
        ({"control.outer": 3.0}, r"control\.outer is a section; expected a table"),
        ({"plant..mass": 1.0}, r"not a dotted path"),
    ],
)
def test_bad_overrides_are_refused_by_path(overrides, message):
    with pytest.raises(ValueError, match=message) as info:
        quadform.run_tracking("paper", overrides=overrides)
    assert "tracking_paper.toml" in str(info.value) or "overrides" in str(info.value)


def test_scenario_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "mine.toml"
    bad.write_text("[plant]\nmass = -2.0\n")
    with pytest.raises(ValueError, match=r"mine\.toml: plant\.mass = -2 is out of range"):
        quadform.run_tracking(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("[plant\nmass = 1")
    with pytest.raises(ValueError, match=r"broken\.toml: not valid TOML"):
        quadform.run_tracking(broken)
    with pytest.raises(ValueError, match=r"not a preset name \(paper, tuned, robust\) nor an existing file"):
        quadform.run_tracking("fastest")


def test_a_partial_scenario_file_takes_the_defaults(tmp_path):
    mine = tmp_path / "short.toml"
    mine.write_text("[sim]\nduration = 2.0\n[reference]\nposition = [1.0, 0.0, 1.0]\n")
    r = quadform.run_tracking(mine)
    assert r.t[-1] == pytest.approx(2.0)
    assert r.reference[0, :3].tolist() == [1.0, 0.0, 1.0]


def test_parse_set_reads_toml_values():
    assert scenarios.parse_set(["plant.mass=1.2", "control.eso=false", "initial.position=[1, 2, 3]"]) == {
        "plant.mass": 1.2, "control.eso": False, "initial.position": [1, 2, 3]}
    with pytest.raises(ValueError, match="expected path=value"):
        scenarios.parse_set(["plant.mass"])
    with pytest.raises(ValueError, match="is not a number"):
        scenarios.parse_set(["plant.mass=heavy"])


def test_formation_paper_preset_is_table_2_exactly():
    doc = load_document(PRESETS / "formation_paper.toml")
    f = doc["formation"]
    assert (f["alpha_ob"], f["delta_ob"]) == (0.65, 0.005)
    assert f["beta_1"][:3] == [200.0] * 3 and f["beta_2"][:3] == [4.0] * 3
    assert f["alpha"] == [0.75, 0.75, 0.75, 0.85] and f["delta"] == [0.2, 0.2, 0.2, 0.1]
    assert f["predictor"] == "paper" and f["reference_leash"] == float("inf")
    assert [v["delay"] for v in doc["vehicles"]] == [0.0, 0.15, 0.10]
    assert [v["position"] for v in doc["vehicles"]] == [[0.0, 0.0, 0.0], [-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]]
    assert [v["psi_deg"] for v in doc["vehicles"]] == [10.0, 0.0, 0.0]
    assert [iv["t0"] for iv in doc["schedule"]] == [0.0, 15.0, 30.0]
    assert [(iv["lambda_x"], iv["lambda_y"], iv["lambda_z"]) for iv in doc["schedule"]] == [
        ([-5.0, 5.0], [-5.0, -5.0], [0.0, 0.0]), ([0.0, 0.0], [-3.0, -6.0], [2.0, 4.0]),
        ([5.0, -5.0], [-5.0, -5.0], [0.0, 0.0])]
    assert doc["leader"]["velocity"] == [0.3, 0.4, 0.2] and doc["leader"]["psi_deg"] == 0.0
    assert doc["link"]["loss_probability"] == 0.0 and doc["link"]["jitter_max"] == 0.0
    # The vehicles fly the paper's tracking controller (Table 1), as in the tracking preset.
    tracking = load_document(PRESETS / "tracking_paper.toml")
    assert doc["control"] == tracking["control"] and doc["plant"] == tracking["plant"]
