"""Log-axis tick labels as plain text.

Matplotlib labels a log axis with mathtext (``$\\mathdefault{10^{-1}}$``). The first mathtext
label of a process builds matplotlib's TeX-like parser, and every label is parsed before it is
measured and drawn: for the run figure of ``glass run`` that was about 0.07 s of its time.
:class:`PlainLogFormatter` gives the same labels (the same ticks, the same values, ``10⁻¹``,
``2×10³``, with a true minus sign) as plain text with Unicode superscripts, which the default
font (DejaVu Sans) has, so they are drawn as ordinary text.
"""

from __future__ import annotations

import re
from typing import Any

from matplotlib.axes import Axes
from matplotlib.ticker import LogFormatterSciNotation

__all__ = ["PlainLogFormatter", "plain_text_label", "set_log_scale"]

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_MATH = re.compile(r"\$\\mathdefault\{(.*)\}\$")
_POWER = re.compile(r"\^\{(-?\d+)\}")
#: what a label may hold besides powers to be rewritten: a sign, digits, %g's point and
#: exponent, and the multiplication sign
_PLAIN = re.compile(r"-?[0-9.e+\-]*(?:\\times)?[0-9]*")


def plain_text_label(label: str) -> str:
    """A mathtext label of matplotlib's log formatter as plain text (``10⁻¹``), or the label
    unchanged when it is anything else (it is then drawn with mathtext, as before)."""
    m = _MATH.fullmatch(label)
    if m is None:
        return label
    body = m.group(1)
    powers = _POWER.findall(body)
    rest = _POWER.sub("", body)
    if len(powers) > 1 or _PLAIN.fullmatch(rest) is None:
        return label
    text = _POWER.sub(lambda p: p.group(1).translate(_SUPERSCRIPT), body)
    return text.replace("\\times", "×").replace("-", "−")


class PlainLogFormatter(LogFormatterSciNotation):
    """Matplotlib's default log-axis formatter, its labels written as plain text."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return plain_text_label(super().__call__(x, pos))


def set_log_scale(ax: Axes, axis: str, **kwargs: Any) -> None:
    """Make the ``axis`` (``"x"`` or ``"y"``) of ``ax`` logarithmic with plain-text labels on
    its major and minor ticks (``kwargs`` go to ``set_xscale`` / ``set_yscale``)."""
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    (ax.set_xscale if axis == "x" else ax.set_yscale)("log", **kwargs)
    target = ax.xaxis if axis == "x" else ax.yaxis
    # the formatters matplotlib's LogScale sets, from the same base and subs
    base, subs = kwargs.get("base", 10.0), kwargs.get("subs")
    target.set_major_formatter(PlainLogFormatter(base))
    target.set_minor_formatter(PlainLogFormatter(base, labelOnlyBase=subs is not None))
