"""Fixed figure layout: a grid of axes with margins given in inches.

Matplotlib's layout engines measure every tick label and title of a figure before it is drawn
(constrained layout), and ``bbox_inches="tight"`` draws the figure once more to crop it. For
the panel figures of a run (:func:`~glass_guidance.plots.figures.scenario_figure`,
:func:`~glass_guidance.plots.figures.four_panel`) that was most of the time of writing them
(0.9 s of layout, a second draw of 0.35 s and 0.4 s of title placement, of a 2.2 s
figure). Those figures have a known
shape, so they are placed here with margins fixed in inches: room for a y tick label of eight
characters and its axis label on the left, for the titles above each panel and the figure's
title, and for the rows of one legend below the panels. Such a figure is marked
(:func:`is_fixed`), and :func:`glass_guidance.io.writers.write_figure` saves it as it is,
without the cropping pass.
"""

from __future__ import annotations

import math
from typing import Any

from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec

__all__ = ["fixed_grid", "place_legend_rows", "legend_rows", "is_fixed"]

#: margins [in]: left (y tick labels and y label), right, top (panel title; + figure title)
LEFT_IN, RIGHT_IN, TOP_IN, SUPTITLE_IN = 0.95, 0.25, 0.45, 0.35
#: space between panels [in]: across (next panel's y labels) and down (x label + title)
WSPACE_IN, HSPACE_IN = 1.05, 0.95
#: height of the x label below the bottom row [in], of one legend row [in]
XLABEL_IN, LEGEND_ROW_IN = 0.55, 0.22

_MARK = "_glass_fixed_layout"


def fixed_grid(fig: Figure, nrows: int, ncols: int) -> GridSpec:
    """A ``nrows`` × ``ncols`` grid on ``fig`` (created without a layout engine) whose margins
    are set by :func:`place_legend_rows` once the legend and title are known."""
    if fig.get_layout_engine() is not None:
        raise ValueError("fixed_grid needs a figure without a layout engine")
    gs = fig.add_gridspec(nrows, ncols)
    setattr(fig, _MARK, gs)
    return gs


def place_legend_rows(fig: Figure, legend_rows: int, title: bool) -> None:
    """Set the margins of the grid of :func:`fixed_grid` for ``legend_rows`` rows of a figure
    legend below the panels and, when ``title``, a figure title above them."""
    gs: GridSpec = getattr(fig, _MARK)
    w, h = fig.get_size_inches()
    top = TOP_IN + (SUPTITLE_IN if title else 0.0)
    bottom = XLABEL_IN + LEGEND_ROW_IN * legend_rows + (0.1 if legend_rows else 0.0)
    nrows, ncols = gs.get_geometry()
    cell_w = (w - LEFT_IN - RIGHT_IN - WSPACE_IN * (ncols - 1)) / ncols
    cell_h = (h - top - bottom - HSPACE_IN * (nrows - 1)) / nrows
    if cell_w <= 0.0 or cell_h <= 0.0:
        raise ValueError(f"a {w:g} x {h:g} in figure is too small for {nrows} x {ncols} panels")
    gs.update(left=LEFT_IN / w, right=1.0 - RIGHT_IN / w, top=1.0 - top / h, bottom=bottom / h,
              wspace=WSPACE_IN / cell_w, hspace=HSPACE_IN / cell_h)
    for ax in fig.axes:  # GridSpec.update moves only the axes of pyplot's figures
        spec = ax.get_subplotspec()
        if spec is not None and spec.get_topmost_subplotspec().get_gridspec() is gs:
            ax.set_subplotspec(spec)
            # a title placed at the top edge: nothing is drawn above these panels, so skip the
            # measuring of the x axis that places it above top ticks (0.4 s for six panels)
            ax.set_title(ax.get_title(), y=1.0)


def legend_rows(n_entries: int, ncol: int) -> int:
    """Rows of a legend of ``n_entries`` in ``ncol`` columns."""
    return math.ceil(n_entries / max(1, ncol)) if n_entries else 0


def is_fixed(fig: Any) -> bool:
    """True for a figure laid out by :func:`fixed_grid` (saved without cropping)."""
    return getattr(fig, _MARK, None) is not None
