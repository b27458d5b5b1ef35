"""Figures: every axis labelled with its unit, legends that list only what is drawn, shared
limits where columns are compared (tests/figure_checks.py), on short runs."""

import matplotlib
import numpy as np
import pytest
from figure_checks import assert_axes_labelled, assert_legends_list_what_is_drawn, assert_rows_share_limits

import drilljax
from drilljax.plots import campbell_figure, mode_shapes_figure, simulation_overview_figure
from drilljax.studies.paper import figures as paper_figures
from drilljax.studies.paper.runs import FIGURES, FigureGroup

matplotlib.use("Agg")
SHORT = ["simulation.duration=0.6", "simulation.window=0.3", "simulation.lateral_modes=8",
         "simulation.torsional_modes=4"]


@pytest.fixture(scope="module")
def runs():
    """Three short runs of `rob` with moving impactors (random start 0) at 10 / 20 / 30 mm, and
    one of `da`, each ``(case, result)``."""
    out = {}
    for c in (0.01, 0.02, 0.03):
        case = drilljax.load_case("rob", [*SHORT, f"impactors.clearance={c}"])
        out[c] = (case, drilljax.check(drilljax.simulate(case, y0=drilljax.case_start(case, drilljax.start_key(0, 0)))))
    case = drilljax.load_case("da", SHORT)
    out["da"] = (case, drilljax.check(drilljax.simulate(case)))
    return out


def test_campbell_legend_lists_only_the_kinds_drawn():
    """A diagram with forward whirl modes only lists forward whirl, the 1X line and the critical
    speeds it marks; not backward or torsional markers that are not there."""
    rpms = np.linspace(0.0, 150.0, 6)
    freqs = np.tile([0.5, 1.2, 50.0], (6, 1))  # the last lies far above the range shown
    whirl = np.tile([1, 1, 0], (6, 1))
    fig = campbell_figure(rpms, freqs, whirl, np.zeros_like(whirl), [{"rpm": 72.0}])
    assert_axes_labelled(fig)
    assert_legends_list_what_is_drawn(fig)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "forward whirl", "synchronous (1X)", "critical speeds"]
    fig = campbell_figure(rpms, freqs, whirl, np.zeros_like(whirl), [])
    assert "critical speeds" not in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_mode_shapes_are_labelled():
    case = drilljax.load_case("rob")
    crit = [c for c in drilljax.modal_analysis(case, shapes=True)["critical_speeds"] if c["whirl"] == "forward"][:2]
    fig = mode_shapes_figure(crit, {"A": 80.0, "B": 95.0}, "rob")
    assert_axes_labelled(fig)
    assert_legends_list_what_is_drawn(fig)


def test_simulation_overview_reads_the_contact_as_a_share(runs):
    """The contact panel is the share of impactors in contact averaged over 50 ms, between 0 and
    1, not a count that switches at every impact."""
    case, res = runs[0.01]
    fig = simulation_overview_figure(case, res)
    assert_axes_labelled(fig)
    assert_legends_list_what_is_drawn(fig)
    contact = fig.axes[3].lines[0].get_ydata()
    assert 0.0 <= contact.min() and contact.max() <= 1.0
    assert len(contact) == res.ts.shape[0] // 50  # one value a 50 ms bin (1 kHz samples)
    fig = simulation_overview_figure(*runs["da"])  # `da` pins B: the figure still draws every panel
    assert_axes_labelled(fig)


def test_paper_time_series_share_each_rows_limits(runs):
    group = FigureGroup("t", "rob at three clearances", (("a", "10 mm"), ("b", "20 mm"), ("c", "30 mm")), "C")
    members = [(*runs[c], lab) for c, lab in ((0.01, "10 mm"), (0.02, "20 mm"), (0.03, "30 mm"))]
    fig = paper_figures.time_series_figure(group, members)
    assert_axes_labelled(fig)
    assert_legends_list_what_is_drawn(fig)
    assert_rows_share_limits(np.array(fig.axes).reshape(2, 3))
    bit = FigureGroup("t", "da", (("a", "da"),), "D", bit_speed=True)
    fig = paper_figures.time_series_figure(bit, [(*runs["da"], "da")])
    assert_axes_labelled(fig)
    assert_legends_list_what_is_drawn(fig)  # the dashed top-drive line is in the legend
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["bit", "top drive"]


def test_paper_impactor_figure(runs):
    """The collision state's axis shows its two states only, each row is labelled (the middle row
    too), and velocities are in mm/s like every other figure's."""
    group = FigureGroup("o", "orbits", (("a", "10 mm"), ("b", "20 mm")), "C", impactor=True)
    fig = paper_figures.impactor_figure(group, [(*runs[0.01], "10 mm"), (*runs[0.02], "20 mm")])
    assert_axes_labelled(fig)
    assert_legends_list_what_is_drawn(fig)
    states = fig.axes[2]  # row-major: the first column's second row
    assert [t.get_text() for t in states.get_yticklabels()] == ["free", "in contact"]
    assert all(ax.get_xlabel() for ax in fig.axes)
    assert all("(mm/s)" in ax.get_ylabel() for ax in fig.axes if "velocity" in ax.get_ylabel())


def test_quick_skips_the_figures_whose_claims_need_longer_runs(tmp_path, runs):
    """Run 0.6 s long, only the figures that need no settling are drawn; the others are named."""
    results = {"da-none": runs["da"], "rob-d10r": runs[0.01], "rob-d20r": runs[0.02], "rob-d30r": runs[0.03]}
    paths, skipped = paper_figures.figures(results, tmp_path, duration=0.6)
    assert [p.name for p in paths] == ["fig15-16_da_coulomb.png"]
    assert {g.stem for g in skipped} == {"fig11-13_rob_clearance", "fig12-13_rob_impactor"}
    assert all(g.settles > 0.6 for g in skipped)
    long = {g.stem for g in FIGURES if g.settles >= 100.0}
    assert "fig20-21_da_long" in long  # 3 s of a 34 rpm string shows nothing of its claim
