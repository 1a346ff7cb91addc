"""Fixed figure layout: a grid of axes with margins given in inches.

Matplotlib's layout engines measure every tick label and title of a figure before it is drawn
(constrained layout), and ``bbox_inches="tight"`` draws the figure once more to crop it. For
the panel figures of a run (:func:`~glass_guidance.plots.figures.scenario_figure`,
:func:`~glass_guidance.plots.figures.four_panel`) that was most of the time of writing them:
the six-panel run figure now draws and saves in 0.51 s instead of 1.20 s (in a process that has
imported matplotlib). Those figures have a known shape, so they are placed here with margins
fixed in inches: room for a y tick label of six characters (``−0.025``) and its axis label on
the left, for the titles above each panel and the lines of the figure's title (wrapped to the
figure's width), and for the rows of one legend below the panels. Such a figure is marked
(:func:`is_fixed`), and :func:`glass_guidance.io.writers.write_figure` saves it as it is,
without the cropping pass.
"""

from __future__ import annotations

import math
import textwrap
from typing import Any

from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec
from matplotlib.layout_engine import PlaceHolderLayoutEngine

__all__ = ["fixed_grid", "fit_margins", "legend_rows", "wrap_title", "is_fixed"]

#: margins [in]: left (y tick labels and y label), right, top (panel titles), and per line of
#: the figure title (its first line starts SUPTITLE_PAD_IN below the top edge)
LEFT_IN, RIGHT_IN, TOP_IN, SUPTITLE_IN, SUPTITLE_PAD_IN = 0.95, 0.25, 0.45, 0.26, 0.12
#: characters of a figure title (12 pt) per inch of width, on the safe side: a longer line wraps
TITLE_CHARS_PER_IN = 9.0
#: space between panels [in]: across (next panel's y labels) and down (x label + title)
WSPACE_IN, HSPACE_IN = 1.05, 0.95
#: height of the x label below the bottom row [in], of one legend row [in]
XLABEL_IN, LEGEND_ROW_IN = 0.55, 0.22

_MARK = "_glass_fixed_layout"


def fixed_grid(fig: Figure, nrows: int, ncols: int) -> GridSpec:
    """A ``nrows`` × ``ncols`` grid on ``fig`` whose margins are set by
    :func:`fit_margins` once the legend and title are known. A layout engine the figure
    got from the rcParams (``figure.autolayout``, ``figure.constrained_layout.use``) is
    switched off."""
    if fig.get_layout_engine() is not None:
        fig.set_layout_engine("none")
    gs = fig.add_gridspec(nrows, ncols)
    setattr(fig, _MARK, gs)
    return gs


def fit_margins(fig: Figure, n_legend_rows: int, title: str | None = None) -> None:
    """Set the margins of the grid of :func:`fixed_grid` for ``n_legend_rows`` rows of a
    figure legend below the panels and, when given, the figure ``title`` above them (wrapped to
    the figure's width, with room for each of its lines)."""
    gs: GridSpec = getattr(fig, _MARK)
    w, h = fig.get_size_inches()
    lines = wrap_title(title, w) if title else []
    if lines:
        fig.suptitle("\n".join(lines), y=1.0 - SUPTITLE_PAD_IN / h, va="top")
    top = TOP_IN + SUPTITLE_IN * len(lines)
    bottom = XLABEL_IN + LEGEND_ROW_IN * n_legend_rows + (0.1 if n_legend_rows else 0.0)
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
            t = ax.title
            ax.set_title(t.get_text(), y=1.0, fontsize=t.get_fontsize(),
                         fontweight=t.get_fontweight())


def wrap_title(title: str, width_in: float) -> list[str]:
    """The lines of a figure title wrapped to ``width_in`` inches (its own line breaks kept;
    :data:`TITLE_CHARS_PER_IN` characters of the title's font to the inch)."""
    chars = max(20, int(width_in * TITLE_CHARS_PER_IN))
    return [part for line in title.splitlines()
            for part in (textwrap.wrap(line, chars, break_on_hyphens=False) or [""])]


def legend_rows(n_entries: int, ncol: int) -> int:
    """Rows of a legend of ``n_entries`` in ``ncol`` columns."""
    return math.ceil(n_entries / max(1, ncol)) if n_entries else 0


def is_fixed(fig: Any) -> bool:
    """True for a figure laid out by :func:`fixed_grid` and still without a layout engine
    (saved without cropping)."""
    engine = fig.get_layout_engine()
    return getattr(fig, _MARK, None) is not None and (
        engine is None or isinstance(engine, PlaceHolderLayoutEngine))
