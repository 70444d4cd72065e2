"""The metrics schemas (the TypedDicts of quadform.metrics) against the dicts that real runs return.

The keys come from the compiled engine (bindings/sim.cpp, bindings/formation.cpp) and from quadform.api; a key
added, dropped or renamed on either side without its TypedDict fails here, and so does a value of another type
(an int where a float is declared, a float where None is declared impossible, a bool for an int).
"""

import types
import typing

import pytest
import quadform
from quadform import metrics


def conforms(value, annotation, where="metrics"):
    """Raise AssertionError naming the path of the first key or value of `value` that `annotation` does not
    allow: a TypedDict's keys must be exactly its declared ones, recursively; int and float are exact (a bool
    is not an int, an int is not a float)."""
    if typing.is_typeddict(annotation):
        assert isinstance(value, dict), f"{where}: {type(value).__name__}, expected a dict"
        declared = annotation.__required_keys__ | annotation.__optional_keys__
        assert set(value) == declared, (f"{where}: keys not in {annotation.__name__}: {sorted(set(value) - declared)}"
                                        f"; declared but missing: {sorted(declared - set(value))}")
        hints = typing.get_type_hints(annotation)
        for key, item in value.items():
            conforms(item, hints[key], f"{where}[{key!r}]")
        return
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for option in typing.get_args(annotation):
            try:
                conforms(value, option, where)
                return
            except AssertionError as exc:
                errors.append(str(exc))
        raise AssertionError(f"{where}: {value!r} is none of {annotation}: {errors}")
    if origin is list:
        assert type(value) is list, f"{where}: {type(value).__name__}, expected a list"
        (element,) = typing.get_args(annotation)
        for i, item in enumerate(value):
            conforms(item, element, f"{where}[{i}]")
        return
    if annotation is None or annotation is type(None):
        assert value is None, f"{where}: {value!r}, expected None"
        return
    assert annotation in (bool, int, float, str), f"{where}: the checker does not know {annotation}"
    assert type(value) is annotation, f"{where}: {value!r} is {type(value).__name__}, expected {annotation.__name__}"


def test_the_checker_refuses_a_key_added_or_missing_and_a_wrong_type():
    axis = {"settling_time_2pct": 1.0, "p2p_ss": None, "max_abs_ss": None, "rms": 0.5}
    conforms(axis, metrics.TrackingAxisMetrics)
    with pytest.raises(AssertionError, match="keys not in TrackingAxisMetrics: \\['new_key'\\]"):
        conforms({**axis, "new_key": 1.0}, metrics.TrackingAxisMetrics)
    with pytest.raises(AssertionError, match="missing: \\['rms'\\]"):
        conforms({k: v for k, v in axis.items() if k != "rms"}, metrics.TrackingAxisMetrics)
    with pytest.raises(AssertionError, match="none of"):
        conforms({**axis, "rms": 1}, metrics.TrackingAxisMetrics)  # an int is not a float
    pair = {"leader": 1, "follower": 2, "tau": 0.1, "intervals": []}
    conforms(pair, metrics.PairMetrics)
    with pytest.raises(AssertionError, match="expected int"):
        conforms({**pair, "leader": True}, metrics.PairMetrics)


@pytest.mark.parametrize("duration", [2.0, 16.0])  # 16 s: the windows from 10 s and 15 s have rows (floats)
def test_tracking_metrics_follow_their_typeddict(duration):
    r = quadform.run_tracking("paper", overrides={"sim.duration": duration})
    conforms(r.metrics, quadform.TrackingMetrics)
    if duration > 15.0:
        assert isinstance(r.metrics["axes"]["x"]["p2p_ss"], float) and isinstance(r.metrics["thrust_mean_ss"], float)
    else:
        assert r.metrics["axes"]["x"]["p2p_ss"] is None and r.metrics["thrust_mean_ss"] is None


def test_formation_metrics_follow_their_typeddict_with_and_without_a_leader_failure():
    plain = quadform.run_formation("tuned", overrides={"sim.duration": 6.0})
    failed = quadform.run_formation("tuned", leader_failure_at=3.0, overrides={"sim.duration": 6.0})
    for r in (plain, failed):
        conforms(r.metrics, quadform.FormationMetrics)
    assert plain.metrics["failed_leader"] is None and plain.metrics["leader_after_failure"] is None
    assert failed.metrics["failed_leader"] == 1 and isinstance(failed.metrics["failed_at"], float)
    assert any(len(p["intervals"]) for p in failed.metrics["pairs"])
    conforms(metrics.worst_case(failed.metrics), metrics.WorstCase, "worst_case")


def test_batch_metrics_without_arrays_follow_the_same_typeddicts():
    tracking = quadform.run_batch("tracking", "tuned", [{"sim.duration": 1.0}], keep_arrays=False)
    formation = quadform.run_batch("formation", "tuned", [{"sim.duration": 1.0}], keep_arrays=False)
    conforms(tracking[0].metrics, quadform.TrackingMetrics)
    conforms(formation[0].metrics, quadform.FormationMetrics)


def test_a_figure_of_a_result_without_arrays_says_why(tmp_path):
    # The arrays are typed Optional (None after keep_arrays=False); the figures now say so instead of failing on
    # None with a TypeError.
    from quadform import plotting

    (bare,) = quadform.run_batch("tracking", "tuned", [{"sim.duration": 1.0}], keep_arrays=False)
    (formation,) = quadform.run_batch("formation", "tuned", [{"sim.duration": 1.0}], keep_arrays=False)
    with pytest.raises(quadform.ScenarioError, match="no time series"):
        plotting.figure_tracking(bare, bare, tmp_path / "t.png")
    for figure in (plotting.figure_formation_errors, plotting.figure_formation_paths):
        with pytest.raises(quadform.ScenarioError, match="no time series"):
            figure(formation, tmp_path / "f.png")
    assert not list(tmp_path.iterdir())
