"""Shared helpers of the reproduction sections: Markdown tables, output files, progress."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

import pandas as pd
from tqdm.auto import tqdm

from glass_guidance.io.writers import write_csv, write_figure, write_parquet, write_text

__all__ = ["md_table", "fmt", "save_table", "save_runs", "save_figure", "steps", "run_rows",
           "TABLES_DIR", "FIGURES_DIR", "RUNS_DIR"]

TABLES_DIR = "tables"
FIGURES_DIR = "figures"
RUNS_DIR = "runs"

T = TypeVar("T")


def fmt(value: Any, spec: str = ".3f", missing: str = "—") -> str:
    """Format a number for a Markdown cell; NaN/None become ``missing``."""
    if value is None:
        return missing
    if isinstance(value, bool | str):
        return str(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(v):
        return missing
    return format(v, spec)


def _cell(value: Any) -> str:
    """Cell text with its pipes escaped (a bare ``|`` would split the Markdown column)."""
    return str(value).replace("|", "\\|")


def md_table(df: pd.DataFrame, formats: Mapping[str, str] | None = None,
             default: str = ".3f", missing: str = "—") -> str:
    """Render ``df`` as a GitHub Markdown table.

    Parameters
    ----------
    df : pandas.DataFrame
        Table to render (index ignored).
    formats : mapping, optional
        Format spec per column (e.g. ``{"diff_s": ".1e"}``); others use ``default``.
    default : str
        Format spec of float columns without an entry in ``formats``.
    missing : str
        Text of NaN / None cells.
    """
    formats = dict(formats or {})
    cols = list(df.columns)
    lines = ["| " + " | ".join(_cell(c) for c in cols) + " |",
             "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        cells = []
        for col, val in zip(cols, row, strict=True):
            if isinstance(val, float) or col in formats:
                cells.append(fmt(val, formats.get(col, default), missing))
            else:
                cells.append(str(val))
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def save_table(df: pd.DataFrame, out_dir: Path, name: str,
               markdown: pd.DataFrame | None = None,
               formats: Mapping[str, str] | None = None) -> str:
    """Write ``tables/<name>.csv`` (raw numbers) and ``tables/<name>.md``; return the Markdown.

    ``markdown`` is an optional display version of the table (e.g. the paper's layout); by
    default the CSV table itself is rendered.
    """
    write_csv(df, Path(out_dir) / TABLES_DIR / f"{name}.csv")
    text = md_table(df if markdown is None else markdown, formats)
    write_text(text, Path(out_dir) / TABLES_DIR / f"{name}.md")
    return text


def save_runs(df: pd.DataFrame, out_dir: Path, name: str) -> None:
    """Write a tidy one-row-per-run table as ``runs/<name>.parquet`` and ``.csv``."""
    write_parquet(df, Path(out_dir) / RUNS_DIR / f"{name}.parquet")
    write_csv(df, Path(out_dir) / RUNS_DIR / f"{name}.csv")


def save_figure(fig: Any, out_dir: Path, name: str, caption: str) -> str:
    """Write ``figures/<name>.png`` (and close the figure); return a Markdown image line."""
    write_figure(fig, Path(out_dir) / FIGURES_DIR / f"{name}.png")
    return f"![{caption}]({FIGURES_DIR}/{name}.png)\n\n*{caption}*\n"


def steps(items: Iterable[T], progress: bool, desc: str, total: int | None = None) -> Iterator[T]:
    """Iterate ``items`` with a nested (transient) tqdm bar when ``progress`` is true."""
    if not progress:
        yield from items
        return
    yield from tqdm(items, desc=desc, total=total, leave=False, position=1, dynamic_ncols=True)


def run_rows(result: Any, **columns: Any) -> pd.DataFrame:
    """One row per run of a SimResult: ``columns`` (scalars or per-run lists) + its metrics."""
    metrics = result.metrics.reset_index(drop=True)
    head = pd.DataFrame({k: (list(v) if isinstance(v, list | tuple) else [v] * len(metrics))
                         for k, v in columns.items()})
    return pd.concat([head, metrics], axis=1)
