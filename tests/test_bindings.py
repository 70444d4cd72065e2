"""The compiled bindings: primitives element-wise, components, validation errors that name the field."""

from pathlib import Path

import numpy as np
import pytest
import quadform
from quadform import _core
from quadform import reference as ref

PAPER = Path(quadform.__file__).parent / "presets" / "tracking_paper.toml"


def test_fal_and_fhan_accept_scalars_and_arrays():
    assert isinstance(quadform.fal(0.3, 0.5, 0.5), float)
    e = np.linspace(-2, 2, 101)
    out = quadform.fal(e, 0.5, 0.5)
    assert out.shape == e.shape
    grid = np.meshgrid(np.linspace(-1, 1, 21), np.linspace(-1, 1, 21))
    assert quadform.fhan(grid[0], grid[1], 2.0, 0.05).shape == (21, 21)


def test_primitives_match_the_reference_to_rounding():
    rng = np.random.default_rng(7)
    e = rng.normal(scale=2.0, size=5000)
    alpha = rng.uniform(0.1, 1.0, size=5000)
    delta = rng.uniform(0.001, 1.0, size=5000)
    np.testing.assert_allclose(quadform.fal(e, alpha, delta), ref.fal(e, alpha, delta), rtol=1e-13, atol=1e-15)
    x1, x2 = rng.normal(scale=3.0, size=(2, 5000))
    r = rng.uniform(0.1, 50.0, size=5000)
    h0 = rng.uniform(0.005, 0.2, size=5000)
    np.testing.assert_allclose(quadform.fhan(x1, x2, r, h0), ref.fhan(x1, x2, r, h0), rtol=1e-12, atol=1e-12)


def test_td_and_esos_step_like_the_reference():
    td = _core.TrackingDifferentiator(_core.TdParams(2.0, 0.05, 0.01))
    td.reset(0.0)
    x1, x2 = 0.0, 0.0
    for k in range(300):
        v = 1.0 if k > 10 else 0.0
        assert td.step(v)
        x1, x2 = ref.td_step(x1, x2, v, 2.0, 0.05, 0.01)[:2]
    assert td.x1 == pytest.approx(x1, abs=1e-12) and td.x2 == pytest.approx(x2, abs=1e-12)

    eso = _core.Eso2(_core.Eso2Params())
    eso.reset(0.0)
    z1, z2 = 0.0, 0.0
    for k in range(300):
        y, b = np.sin(0.05 * k), 0.3
        eso.step(y, b)
        z1, z2 = ref.eso2_step(z1, z2, y, b, 100.0, 300.0, 0.5, 0.5, 0.01)
    assert eso.z1 == pytest.approx(z1, abs=1e-12) and eso.z2 == pytest.approx(z2, abs=1e-10)


def test_observer_stability_matches_the_reference():
    p = _core.Eso3Params()
    assert p.spectral_radius() == pytest.approx(ref.eso_spectral_radius_3(200, 600, 2000, 0.5, 0.25, 0.5, 0.01))
    with pytest.raises(ValueError, match=r"beta1 .*unstable at h = 0\.01"):
        _core.Eso3(_core.Eso3Params(400.0, 600.0, 2000.0, 0.5, 0.25, 0.5, 0.01))


@pytest.mark.parametrize(
    "field, value, allowed",
    [("mass", 0.0, r"\(0, inf\)"), ("inertia_y", -1e-3, r"\(0, inf\)"), ("thrust_coefficient", float("nan"), "")],
)
def test_plant_refuses_bad_params_naming_the_field(field, value, allowed):
    p = _core.QuadrotorParams()
    setattr(p, field, value)
    with pytest.raises(ValueError, match=rf"plant\.{field} .*{allowed}"):
        _core.Quadrotor(p)


def test_mixer_round_trip_and_hover():
    p = _core.QuadrotorParams()
    assert p.hover_rotor_speed() == pytest.approx(211.2, abs=0.05)
    mixer = _core.Mixer(p)
    w = np.array([200.0, 215.0, 190.0, 240.0])
    back, saturated = mixer.rotor_speeds(mixer.wrench(w))
    assert not saturated
    np.testing.assert_allclose(back, w, rtol=1e-12)
    paper_plant = ref.load_scenario(str(PAPER))["plant"]
    np.testing.assert_allclose(mixer.matrix, ref.mixing_matrix(ref.plant_params(paper_plant)), rtol=1e-15)


def test_controller_step_never_raises_on_nan():
    ctrl = _core.TrackingController(_core.QuadrotorParams(), _core.TrackingControllerParams(), 0.01)
    state = np.zeros(12)
    ctrl.reset(state)
    out = ctrl.step(np.full(12, np.nan), _core.TrackingSetpoint([0.0, 0.0, 1.0], 0.0))
    assert not out.valid and np.all(np.isfinite(out.rotor_speed))
    out = ctrl.step(state, _core.TrackingSetpoint([0.0, 0.0, 1.0], 0.0))
    assert out.valid and out.wrench[0] > 9.81


def test_controller_configuration_errors_name_the_path():
    c = _core.TrackingControllerParams()
    c.outer.beta_02 = -1.0
    with pytest.raises(ValueError, match=r"control\.outer\.beta_02 = -1 is out of range: allowed \(0, inf\)"):
        _core.TrackingController(_core.QuadrotorParams(), c, 0.01)
    with pytest.raises(ValueError, match=r"control_period .*\(0, inf\)"):
        _core.TrackingController(_core.QuadrotorParams(), _core.TrackingControllerParams(), -0.01)
