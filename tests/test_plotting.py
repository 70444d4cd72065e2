"""Fig 2's error panels: the x, y, z errors of both runs in mm over the steady-state window, so that the ESO's
benefit is visible (on the 3 m axes of the channels it is a wiggle)."""

from __future__ import annotations

import numpy as np
import pytest
from quadform import plotting, run_tracking


@pytest.fixture(scope="module")
def figure(tmp_path_factory):
    """GIVEN Simulation 1 with and without ESO WHEN Fig 2 is drawn THEN the figure (captured before saving)."""
    captured = {}
    save = plotting._save

    def keep(fig, path):
        captured["fig"] = fig
        return save(fig, path)

    with_eso, without_eso = run_tracking("paper", eso=True), run_tracking("paper", eso=False)
    plotting._save = keep
    try:
        path = plotting.figure_tracking(with_eso, without_eso, tmp_path_factory.mktemp("fig") / "fig2.png")
    finally:
        plotting._save = save
    assert path.stat().st_size > 0
    return captured["fig"], with_eso, without_eso


def test_fig2_has_the_four_channels_and_three_error_panels_in_mm(figure):
    fig, _, _ = figure
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["x [m]", "y [m]", "z [m]", "psi [deg]", "x error [mm]", "y error [mm]", "z error [mm]"]
    assert all(ax.get_xlabel() == "t [s]" for ax in fig.axes[2:])


@pytest.mark.parametrize("panel, col", [(4, 0), (5, 1), (6, 2)])
def test_the_error_panels_plot_both_runs_errors_over_the_steady_window(figure, panel, col):
    fig, with_eso, without_eso = figure
    lines = fig.axes[panel].get_lines()
    assert [line.get_label() for line in lines[:2]] == ["with ESO", "without ESO"]
    for line, run in zip(lines[:2], (with_eso, without_eso)):
        window = run.t >= plotting.STEADY_START
        np.testing.assert_array_equal(line.get_xdata(), run.t[window])
        np.testing.assert_allclose(line.get_ydata(), (run.state[window, col] - run.reference[window, col]) * 1e3)


def test_the_x_error_panel_shows_the_eso_benefit_on_its_scale(figure):
    """The paper's claim of Fig 2 on the panel itself: without ESO the x error spans several times more."""
    fig, _, _ = figure
    with_line, without_line = fig.axes[4].get_lines()[:2]
    span = [float(np.ptp(line.get_ydata())) for line in (with_line, without_line)]
    assert span[1] > 2.0 * span[0] > 0.0
    low, high = fig.axes[4].get_ylim()
    assert high - low < 10.0 * span[1]  # the axis is scaled to the errors (mm), not to the 3 m step
