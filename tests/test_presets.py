"""The presets have one source of truth: the TOML files compose (``base``) instead of copying sections, the C++
copy of every preset (quadform/sim/presets.hpp, which the C++ tests and benchmarks use) equals its file field
by field, and the compiled structs' defaults are the paper presets."""

from __future__ import annotations

from pathlib import Path

import pytest
from quadform import _core
from quadform.api import scenario
from quadform.scenarios import PRESETS_DIR, ScenarioError, compose, load_document, parse_document, to_plain

KINDS = ("tracking", "formation")
NAMES = ("paper", "tuned", "robust")


def _differences(a, b, path=""):
    """The dotted paths at which two plain scenarios differ (a scenario holds no NaN; inf equals inf)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in sorted(set(a) | set(b)):
            out += _differences(a.get(key), b.get(key), f"{path}.{key}" if path else key)
        return out
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


# GIVEN a shipped preset WHEN the C++ copy of it is built THEN every field equals the file's
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", NAMES)
def test_the_cpp_presets_equal_the_toml_files(kind, name):
    cpp = getattr(_core, f"{kind}_preset")(name)
    assert cpp.validate() is None
    assert _differences(to_plain(cpp), to_plain(scenario(kind, name)[0])) == []


# GIVEN the compiled structs WHEN default-constructed THEN they are the paper presets, every field
@pytest.mark.parametrize("kind, struct", [("tracking", _core.TrackingScenario), ("formation", _core.FormationScenario)])
def test_the_compiled_defaults_are_the_paper_presets(kind, struct):
    assert _differences(to_plain(struct()), to_plain(scenario(kind, "paper")[0])) == []


def test_a_preset_name_the_cpp_copy_does_not_have_is_refused_by_name():
    with pytest.raises(ValueError, match="preset 'fast': not one of paper, tuned, robust"):
        _core.formation_preset("fast")


# GIVEN a derived preset WHEN its own lines are compared with what its base gives THEN none repeats its base:
# a section copied back into it (the duplication this replaces) fails here.
@pytest.mark.parametrize("file", sorted(p.name for p in PRESETS_DIR.glob("*.toml")))
def test_no_preset_repeats_what_its_base_gives(file):
    path = PRESETS_DIR / file
    own = parse_document(path)
    if "base" not in own:
        assert file == "tracking_paper.toml"  # the one root: every other preset is written on it
        return
    below = compose({"base": own["base"]}, path)  # what the preset is written on

    def repeated(mine, theirs, where):
        for key, value in mine.items():
            dotted = f"{where}.{key}" if where else key
            if key == "base" and not where:
                continue
            if isinstance(value, dict) and isinstance(theirs.get(key), dict):
                yield from repeated(value, theirs[key], dotted)
            elif key in theirs and theirs[key] == value:
                yield dotted

    assert list(repeated(own, below, "")) == []


# Composition itself, on files in a temporary folder.

def _files(tmp_path: Path, **texts: str) -> Path:
    for name, text in texts.items():
        (tmp_path / f"{name}.toml").write_text(text)
    return tmp_path


def test_a_base_is_composed_under_the_file_tables_key_by_key_arrays_whole(tmp_path):
    _files(tmp_path,
           a='[plant]\nmass = 1.0\narm_length = 0.24\n[[vehicles]]\ndelay = 0.0\n[[vehicles]]\ndelay = 0.1\n',
           b='base = "a.toml"\n[plant]\nmass = 2.0\n[[vehicles]]\ndelay = 0.3\n')
    doc = load_document(tmp_path / "b.toml")
    assert doc == {"plant": {"mass": 2.0, "arm_length": 0.24}, "vehicles": [{"delay": 0.3}]}


def test_bases_apply_in_order_with_chosen_sections_and_nest(tmp_path):
    _files(tmp_path,
           root='[plant]\nmass = 1.0\n[control]\neso = true\n[sim]\nduration = 10.0\n',
           mid='base = "root.toml"\n[control]\neso = false\n',
           top='base = ["root.toml", { file = "mid.toml", sections = ["control"] }]\n[sim]\nduration = 5.0\n')
    assert load_document(tmp_path / "top.toml") == {
        "plant": {"mass": 1.0}, "control": {"eso": False}, "sim": {"duration": 5.0}}


@pytest.mark.parametrize("base, message", [
    ('"nowhere.toml"', "base: 'nowhere.toml' is not a file next to it"),
    ('"self.toml"', "base: 'self.toml' is this file or one it is based on (a cycle)"),
    ("3", "base must be a file name, or a list of file names"),
    ("[]", "base must be a file name, or a list of file names"),
    ('[{ file = "a.toml", sections = "plant" }]', "base: sections of 'a.toml' must be a list of section names"),
    ('[{ file = "a.toml", sections = ["sensors"] }]', "base: 'a.toml' has no section 'sensors'; it has: plant"),
    ('[{ path = "a.toml" }]', "base must be a file name, or a list of file names"),
])
def test_a_bad_base_is_one_line_naming_the_file_and_base(tmp_path, base, message):
    _files(tmp_path, a="[plant]\nmass = 1.0\n", self=f"base = {base}\n")
    with pytest.raises(ScenarioError) as info:
        load_document(tmp_path / "self.toml")
    assert str(info.value).startswith("self.toml: ")
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_a_cycle_through_another_file_is_refused(tmp_path):
    _files(tmp_path, a='base = "b.toml"\n', b='base = "a.toml"\n')
    with pytest.raises(ScenarioError, match="a cycle"):
        load_document(tmp_path / "a.toml")


def test_an_edit_of_a_base_is_seen_by_the_next_run(tmp_path):
    """The compiled scenario is cached per content: of the file and of every base under it."""
    base = tmp_path / "base.toml"
    base.write_text(f'base = "{PRESETS_DIR / "tracking_paper.toml"}"\n[plant]\nmass = 1.1\n')
    (tmp_path / "run.toml").write_text('base = "base.toml"\n[sim]\nduration = 1.0\n')
    assert scenario("tracking", tmp_path / "run.toml")[0].plant.mass == 1.1
    base.write_text(f'base = "{PRESETS_DIR / "tracking_paper.toml"}"\n[plant]\nmass = 1.3\n')
    assert scenario("tracking", tmp_path / "run.toml")[0].plant.mass == 1.3


def test_a_user_file_on_a_shipped_preset_runs_as_that_preset_with_its_change(tmp_path):
    (tmp_path / "heavy.toml").write_text(f'base = "{PRESETS_DIR / "formation_tuned.toml"}"\n[plant]\nmass = 1.2\n')
    sc = scenario("formation", tmp_path / "heavy.toml")[0]
    want = to_plain(scenario("formation", "tuned", {"plant.mass": 1.2})[0])
    assert _differences(to_plain(sc), want) == []


def test_the_100_follower_benchmark_is_the_same_scenario_in_cpp_and_python():
    """cpp/bench's BM_Formation100Followers (grid_formation of presets::formation_tuned, 10 a row, 4 m apart,
    50 s) and quadform bench's (the tuned preset with bench.engine.big_formation_overrides)."""
    from quadform.bench.engine import big_formation_overrides

    cpp = _core.grid_formation(_core.formation_preset("tuned"), 100, 4.0, 10)
    cpp.sim.duration = 50.0
    python = scenario("formation", "tuned", big_formation_overrides(100, 50.0))[0]
    assert _differences(to_plain(cpp), to_plain(python)) == []
