"""``quadform study effects``: the truth world's effects table and the presets' frontier."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from quadform import study

IDEAL = json.loads((Path(__file__).parent / "data" / "ideal_world_metrics.json").read_text())


@pytest.fixture(scope="module")
def effects_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("effects")
    assert study.main(["effects", "--seeds", "2", "--threads", "2", "--out", str(out)]) == 0
    return out


def test_the_ideal_row_is_the_ideal_world(effects_out):
    payload = json.loads((effects_out / "effects.json").read_text())
    ideal = payload["effects"][0]
    assert ideal["effect"].startswith("ideal")
    for preset in ("paper", "tuned"):
        for eso in (True, False):
            axes = IDEAL[f"trk_{preset}_{eso}"]["axes"]
            cell = ideal["cells"][f"tracking/{preset}/{'eso' if eso else 'no_eso'}"]
            assert cell["median"] == max(axes["x"]["p2p_ss"], axes["y"]["p2p_ss"])
    # The paper formation diverges in the ideal world (Results): the study says so rather than a number.
    cell = ideal["cells"]["formation/paper/eso"]
    assert cell["median"] is None and cell["diverged"] == 1
    assert cell["diverged_at"] == pytest.approx(IDEAL["frm_paper"]["diverged_at"])


def test_each_effect_moves_the_runs_and_the_random_ones_ran_for_each_seed(effects_out):
    payload = json.loads((effects_out / "effects.json").read_text())
    ideal = payload["effects"][0]["cells"]["tracking/tuned/eso"]["median"]
    by_name = {row["effect"]: row for row in payload["effects"]}
    assert by_name["mass x1.3"]["cells"]["tracking/tuned/eso"]["median"] > ideal
    noise = next(row for name, row in by_name.items() if name.startswith("sensor noise"))
    assert noise["cells"]["tracking/tuned/eso"]["runs"] == 2
    assert by_name["mass x1.3"]["cells"]["tracking/tuned/eso"]["runs"] == 1


def test_the_frontier_brackets_the_nominal_vehicle(effects_out):
    payload = json.loads((effects_out / "effects.json").read_text())
    rows = [r for r in payload["frontier"] if r["preset"] == "tuned"]
    assert rows
    for row in rows:
        nominal = row["grid"].index(0.0 if row["field"] == "truth.motor_time_constant" else 1.0)
        assert row["flies"][nominal], row["field"]
        assert not all(row["flies"]), row["field"]  # every grid reaches a value that fails
    text = (effects_out / "effects.md").read_text()
    assert "| mass factor |" in text and "(fails at" in text


def test_an_unwritable_out_is_refused_before_any_run(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "study", "effects", "--out", str(blocker / "x")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "--out" in p.stderr and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
