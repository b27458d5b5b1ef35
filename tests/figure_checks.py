"""What can be checked of a figure: every axis labelled with its unit, legends that list only (and
all) the artists drawn, and shared limits where columns are compared."""

from __future__ import annotations

import re

import numpy as np

UNIT = re.compile(r"\([^()]+\)\s*$")  # "speed (rpm)", "z (mm)", "in contact (1, 50 ms mean)"


def _has_data(artist) -> bool:
    for getter in ("get_xydata", "get_offsets", "get_paths"):
        if hasattr(artist, getter):
            data = getattr(artist, getter)()
            return len(data) > 0
    return True


def _drawn(ax) -> list:
    return [a for a in (*ax.lines, *ax.collections, *ax.patches) if _has_data(a)]


def assert_axes_labelled(fig) -> None:
    """Every axes that draws something has a y label ending in its unit in parentheses unless it
    shares its y axis with an axes to its left in the same row (whose label then serves it), and an
    x label with its unit unless it shares its x axis with an axes below it in the same column."""
    axes = [ax for ax in fig.axes if ax.get_visible() and _drawn(ax)]
    for ax in axes:
        box = ax.get_position()
        if not ax.get_ylabel():
            left = [o for o in ax.get_shared_y_axes().get_siblings(ax) if o is not ax
                    and abs(o.get_position().y0 - box.y0) < 1e-3 and o.get_position().x0 < box.x0]
            assert left and any(UNIT.search(o.get_ylabel()) for o in left), \
                f"no y label on {ax.get_title()!r} and none to its left"
        else:
            assert UNIT.search(ax.get_ylabel()), f"y label without a unit: {ax.get_ylabel()!r} ({ax.get_title()!r})"
        if ax.get_xlabel():
            assert UNIT.search(ax.get_xlabel()), f"x label without a unit: {ax.get_xlabel()!r}"
            continue
        below = [o for o in ax.get_shared_x_axes().get_siblings(ax) if o is not ax
                 and abs(o.get_position().x0 - box.x0) < 1e-3 and o.get_position().y0 < box.y0]
        assert below and any(UNIT.search(o.get_xlabel()) for o in below), \
            f"no x label on {ax.get_title() or ax.get_ylabel()!r} and none below it"


def assert_legends_list_what_is_drawn(fig) -> None:
    """Each legend lists exactly the labelled artists its axes draw (with data), no more, no fewer."""
    for ax in fig.axes:
        legend = ax.get_legend()
        labelled = {a.get_label() for a in (*_drawn(ax), *ax.containers) if not a.get_label().startswith("_")}
        if legend is None:
            continue
        listed = [t.get_text() for t in legend.get_texts()]
        assert len(listed) == len(set(listed)), f"a label listed twice: {listed}"
        assert set(listed) == labelled, f"legend {listed} against artists drawn {sorted(labelled)}"
    figure_legends = [lg for lg in fig.legends]
    for lg in figure_legends:
        listed = {t.get_text() for t in lg.get_texts()}
        drawn = {a.get_label() for ax in fig.axes for a in _drawn(ax)}
        assert listed <= drawn, f"figure legend {sorted(listed)} lists what is not drawn"


def assert_rows_share_limits(axes_grid) -> None:
    """The axes of each row of a grid (rows x columns) show the same y range."""
    for row in np.atleast_2d(axes_grid):
        lims = {tuple(np.round(ax.get_ylim(), 12)) for ax in row}
        assert len(lims) == 1, f"a row's columns show different y ranges: {lims}"
