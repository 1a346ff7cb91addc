"""Result writers: atomic files, staged output directories, figures that cannot lose data.

* Every file is written under a temporary name in its directory and renamed into place, so a
  crash or Ctrl-C never leaves a half-written file. The temporary file is created with mode
  ``0o666`` filtered by the process umask (as ``open()`` does), so results get the usual
  permissions (``0644`` under umask ``022``), never ``mkstemp``'s private ``0600``.
* :func:`check_out_dir` tells, without creating anything, whether an output directory can be
  made and written (run it before any simulation).
* :func:`write_staged` writes a command's files into ``OUT/.staging-<pid>-<token>/`` and moves
  them into ``OUT`` once all are complete: a failure or an interruption (Ctrl-C, SIGTERM)
  removes the staging directory and any directory it created, so nothing is left behind. A
  staging directory of a process that no longer exists (``kill -9``) is removed by the next
  call on the same ``OUT``.
* :func:`write_figure_safely` builds and saves a figure; any failure of the plotting stack
  (e.g. coordinates matplotlib cannot draw) becomes a one-line :class:`FigureWarning` and the
  figure is skipped; the data files are never lost to a figure.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import shutil
import signal
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from glass_guidance.core.interrupts import raise_if_interrupt

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["atomic_write", "write_csv", "write_json", "write_parquet", "write_text",
           "write_figure", "write_figure_safely", "to_jsonable", "check_out_dir",
           "write_staged", "remove_stale_staging", "deferred_signals", "OutputDirError",
           "GlassWarning", "FigureWarning", "STAGING_PREFIX"]

#: prefix of the staging directories :func:`write_staged` makes inside an output directory
STAGING_PREFIX = ".staging-"
_STAGING_RE = re.compile(r"^\.staging-(\d+)-[0-9a-f]+$")


class OutputDirError(ValueError):
    """An output path that cannot be used (one line naming the option and the path)."""


class GlassWarning(UserWarning):
    """Something the user should know that does not make the results wrong (one line)."""


class FigureWarning(GlassWarning):
    """A figure could not be drawn or saved; the data files were written."""


def _create_tmp(directory: Path, name: str) -> Path:
    """A new empty file next to ``name`` in ``directory``, mode 0o666 & ~umask."""
    while True:
        tmp = directory / f".{name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
        os.close(fd)
        return tmp


def atomic_write(path: str | os.PathLike, writer: Callable[[Path], object]) -> Path:
    """Call ``writer(tmp_path)`` then rename the temporary file to ``path``.

    The temporary file is created (empty) with mode ``0o666 & ~umask`` before ``writer``
    writes it, so the final file has the permissions any newly created file would have.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = _create_tmp(path.parent, path.name)
    try:
        writer(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


# ---------------------------------------------------------------------- output directories
def check_out_dir(out: str | os.PathLike, option: str = "--out") -> None:
    """Check that ``out`` is, or can be created as, a writable directory; create nothing.

    Raises
    ------
    OutputDirError
        One line naming ``option`` and the path: ``out`` (or one of its parents) exists and is
        not a directory, or the directory (or the nearest existing parent) is not writable.
    """
    out = Path(out)
    probe = out
    while True:
        try:
            probe.stat()
        except FileNotFoundError:
            parent = probe.parent
            if parent == probe:  # pragma: no cover - the root always exists
                raise OutputDirError(f"{option}: {out}: cannot be created") from None
            probe = parent
            continue
        except NotADirectoryError:  # some parent is a file: find it
            probe = probe.parent
            continue
        except OSError as exc:
            raise OutputDirError(f"{option}: {out}: cannot be used "
                                 f"({exc.strerror or exc})") from None
        break
    if not probe.is_dir():
        if probe == out:
            raise OutputDirError(f"{option}: {out} exists and is not a directory")
        raise OutputDirError(f"{option}: {out}: cannot be created, {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        if probe == out:
            raise OutputDirError(f"{option}: {out}: directory is not writable")
        raise OutputDirError(f"{option}: {out}: cannot be created, {probe} is not writable")


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    except OverflowError:
        return False
    return True


def remove_stale_staging(out: str | os.PathLike) -> list[Path]:
    """Remove ``OUT/.staging-<pid>-*`` directories whose process no longer exists.

    Staging directories of live processes (a concurrent command on the same ``OUT``) and
    names this module did not make are left alone (nothing ever reads them). Returns what
    was removed.
    """
    removed: list[Path] = []
    try:
        entries = list(Path(out).iterdir())
    except OSError:
        return removed
    for p in entries:
        m = _STAGING_RE.match(p.name)
        if m and int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1))):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT/SIGTERM during a short critical section, then act on them.

    In the main thread, a signal that arrives inside the block is recorded and re-delivered
    (with the handler in force before the block) when the block ends; elsewhere a no-op.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    sigs = [s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None]
    old = {s: h for s in sigs if (h := signal.getsignal(s)) is not None}
    for s in old:
        signal.signal(s, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        for s in dict.fromkeys(caught):
            signal.raise_signal(s)


def write_staged(out: str | os.PathLike, write: Callable[[Path], list[Path]]) -> list[Path]:
    """Run ``write(staging_dir)`` and move the files it returns into ``out``.

    ``out`` (and missing parents) is created when needed. The staging directory
    ``out/.staging-<pid>-<token>`` is removed in every case; if ``write`` or a move fails or is
    interrupted, the directories this call created are removed as well (``out`` is left as it
    was, except that files already moved stay). Stale staging directories of dead processes
    are removed first (:func:`remove_stale_staging`).

    Returns
    -------
    list of Path
        The files in ``out``, in the order ``write`` returned them.
    """
    out = Path(out)
    created: list[Path] = []
    p = out
    while not p.exists() and p.parent != p:
        created.append(p)
        p = p.parent
    out.mkdir(parents=True, exist_ok=True)
    ok = False
    staging: Path | None = None
    try:
        remove_stale_staging(out)
        staging = out / f"{STAGING_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
        staging.mkdir()
        files = write(staging)
        final = []
        with deferred_signals():
            for f in files:
                dest = out / Path(f).relative_to(staging)
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(f, dest)
                final.append(dest)
        ok = True
        return final
    finally:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if not ok:
            for d in created:  # innermost first; only if still empty
                try:
                    d.rmdir()
                except OSError:
                    break


def to_jsonable(obj: Any) -> Any:
    """Convert NumPy scalars/arrays and non-finite floats (→ ``None``) for JSON."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(obj: Any, path: str | os.PathLike) -> Path:
    """Write ``obj`` as indented JSON (NaN/inf become ``null``)."""
    text = json.dumps(to_jsonable(obj), indent=2, sort_keys=False)
    return atomic_write(path, lambda p: p.write_text(text + "\n"))


def write_text(text: str, path: str | os.PathLike) -> Path:
    """Write a text file (Markdown, TOML, ...)."""
    return atomic_write(path, lambda p: p.write_text(text))


def write_csv(table: Any, path: str | os.PathLike) -> Path:
    """Write a table as CSV without the index.

    Parameters
    ----------
    table : pandas.DataFrame, RunTimeSeries or mapping of str to 1-D array
        The columns. Integer, boolean and float64 columns of a mapping or a
        :class:`~glass_guidance.sim.result.RunTimeSeries` are written here, byte for byte as
        ``DataFrame.to_csv(index=False)`` writes them (shortest round-trip floats, NaN as an
        empty field), without importing pandas; other columns go through pandas.
    path : str or path-like
        Target file (written atomically).
    """
    if hasattr(table, "has_frame"):  # a RunTimeSeries: its frame, or its arrays
        table = table.to_pandas() if table.has_frame else {c: table[c] for c in table.columns}
    if hasattr(table, "to_csv"):  # a DataFrame
        return atomic_write(path, lambda p: table.to_csv(p, index=False))
    keys = list(table)
    cols = [np.asarray(table[k]) for k in keys]
    if any(not isinstance(k, str) or not _plain_csv_name(k) for k in keys) or any(
            c.ndim != 1 or not (c.dtype.kind in "biu" or c.dtype == np.float64) for c in cols):
        import pandas as pd

        frame = pd.DataFrame(dict(zip(keys, cols, strict=True)))
        return atomic_write(path, lambda p: frame.to_csv(p, index=False))
    fields = [_csv_field_strings(c) for c in cols]
    if len(fields) == 1:  # a lone empty field is quoted, as the csv module does
        fields = [[f or '""' for f in fields[0]]]
    text = ",".join(keys) + "\n" + "".join(",".join(row) + "\n"
                                            for row in zip(*fields, strict=True))
    return atomic_write(path, lambda p: Path(p).write_text(text, encoding="utf-8"))


def _plain_csv_name(name: str) -> bool:
    """A column name CSV writes unquoted (no separator, quote or line break)."""
    return not any(ch in name for ch in ',"\r\n') and name.strip() == name and name != ""


def _csv_field_strings(col: np.ndarray) -> list[str]:
    """The CSV fields of an integer, boolean or float64 column as pandas writes them."""
    if col.dtype.kind == "f":
        return ["" if v != v else repr(v) for v in col.tolist()]
    if col.dtype.kind == "b":
        return ["True" if v else "False" for v in col.tolist()]
    return [str(v) for v in col.tolist()]


def write_parquet(df: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Write a DataFrame as Parquet (pyarrow engine)."""
    return atomic_write(path, lambda p: df.to_parquet(p, index=False, engine="pyarrow"))


def write_figure(fig: Any, path: str | os.PathLike, dpi: int = 130) -> Path:
    """Save a matplotlib figure (format from the suffix) and close it.

    The saved area is the figure's contents (``bbox_inches="tight"``): a layout engine places
    the axes but does not shrink a title or label wider than the figure, which would otherwise
    be cut off at the edge (it costs a second draw). A figure laid out with fixed margins
    (:func:`glass_guidance.plots.layout.is_fixed`) is saved whole, in one draw.
    """
    import matplotlib.pyplot as plt

    from glass_guidance.plots.layout import is_fixed

    suffix = Path(path).suffix.lstrip(".") or "png"
    bbox = None if is_fixed(fig) else "tight"
    # zlib level 1: half the encoding time of the default 6 for ~15 % more bytes (a run's
    # 1950 x 1170 figure: 0.07 s and 219 KiB against 0.14 s and 191 KiB)
    extra = {"pil_kwargs": {"compress_level": 1}} if suffix == "png" else {}
    try:
        return atomic_write(path, lambda p: fig.savefig(p, dpi=dpi, format=suffix,
                                                         bbox_inches=bbox, **extra))
    finally:
        plt.close(fig)


def write_figure_safely(build: Callable[[], Any], path: str | os.PathLike, dpi: int = 130
                        ) -> Path | None:
    """Build a figure with ``build()`` and save it to ``path``; never raise for a plot.

    Any exception from building or drawing (matplotlib cannot draw every finite input, e.g. a
    curve of radius 1e308) becomes a one-line :class:`FigureWarning` naming the file and the
    error, and ``None`` is returned; NumPy/matplotlib ``RuntimeWarning``s raised while drawing
    are silenced. Files written before are untouched.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    fig = None
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # overflow in the drawing arithmetic is the failure reported below, not news
            warnings.simplefilter("ignore", RuntimeWarning)
            fig = build()
            return write_figure(fig, path, dpi=dpi)
    except Exception as exc:  # noqa: BLE001 - a figure must never cost the data
        raise_if_interrupt(exc)
        if fig is not None:
            plt.close(fig)
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        warnings.warn(f"{path.name} not written: the figure could not be drawn "
                      f"({type(exc).__name__}{': ' + msg if msg else ''}); the data files are "
                      "complete", FigureWarning, stacklevel=2)
        return None
