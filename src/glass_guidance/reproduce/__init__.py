"""Reproduction of the GLASS paper: tables, figures and one report, regenerated from scratch.

``reproduce(out_dir)`` runs every section of :data:`SECTIONS` in order and writes
``out_dir/report.md`` (each reproduced number beside the paper's, closing with the errata notes),
``out_dir/report.html`` (the same report as one self-contained page: figures embedded, errata
mentions linked to their notes; see :mod:`glass_guidance.reproduce.report_html`),
``out_dir/tables/*.csv|md``,
``out_dir/runs/*.parquet|csv`` (one row per simulated run), ``out_dir/figures/*.png`` and
``out_dir/reproduce.json`` (section status and timings).

Adding a section
----------------
Write a module ``glass_guidance/reproduce/<name>.py`` with::

    def section(out_dir: Path, progress: bool) -> str:   # returns Markdown
        ...

and add one line to :data:`SECTIONS`: ``("Title", "<name>")``. An entry may also be a callable,
or ``"package.module:function"``. Entries given by name are imported only when they run, so a
section that fails (even at import) is reported in ``report.md`` without stopping the others;
:func:`reproduce` raises :class:`ReproductionError` at the end if any section failed.
"""

from __future__ import annotations

import importlib
import os
import platform
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from tqdm.auto import tqdm

from glass_guidance.core.interrupts import interrupts_outside_compiled_code, raise_if_interrupt
from glass_guidance.io.writers import write_json, write_text
from glass_guidance.reproduce.errata_notes import errata_markdown
from glass_guidance.reproduce.report_html import write_report_html

__all__ = ["reproduce", "SECTIONS", "SectionFn", "SectionOutcome", "ReproductionError",
           "resolve_section", "run_section", "run_sections"]

SectionFn = Callable[[Path, bool], str]

#: Title of the report's closing section (the errata notes the sections link to).
ERRATA_HEADING = "Errata notes"

#: Registry of report sections, in report order: ``(title, module name | "mod:func" | callable)``.
SECTIONS: list[tuple[str, SectionFn | str]] = [
    ("Table 1 — initial conditions", "table1"),
    ("Table 2 — tube-entry times, ideal kinematics", "table2"),
    ("Table 3 — heading mismatch with a first-order course loop", "table3"),
    ("Comparative study — GLASS vs arcsine at matched initial heading", "arcsine_study"),
    ("Ellipse and Lamé standoff curves", "curves"),
    ("The paper's printed sign diverges (errata item 1)", "paper_sign"),
    ("6-DOF OS4 quadrotor — paper cascade vs improved (Figs. 7–8)", "os4"),
    ("Baseline laws — GLASS vs Frew, Nelson, ArduPilot L1, PX4 NPFG, arcsine", "comparison"),
]


#: The order sections given by name start in when they run in parallel (a section not listed
#: starts after these, in report order): the comparison first, the longest (on a cold cache it
#: compiles the course-loop and kinematic integrators that most other sections fly), then the
#: 6-DOF, the only one on the OS4, so that the two compile different integrators at once and
#: the sections after them find theirs compiled.
START_ORDER: tuple[str, ...] = ("comparison", "os4", "arcsine_study", "curves", "table3",
                                "table2")


class ReproductionError(RuntimeError):
    """One or more report sections failed (the report was still written)."""


@dataclass
class SectionOutcome:
    """Result of running one section."""

    title: str
    markdown: str
    seconds: float
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True if the section ran without raising."""
        return self.error is None


def resolve_section(entry: SectionFn | str) -> SectionFn:
    """Turn a registry entry into its callable (imports the module when given by name)."""
    if callable(entry):
        return entry
    module, _, func = entry.partition(":")
    if "." not in module:
        module = f"{__name__}.{module}"
    return getattr(importlib.import_module(module), func or "section")


def run_section(out_dir: Path, title: str, entry: SectionFn | str,
                progress: bool = False) -> SectionOutcome:
    """Run one section, catching its failure (the outcome then holds the error)."""
    t0 = time.perf_counter()
    try:
        markdown = resolve_section(entry)(out_dir, progress)
        error = None
    except Exception as exc:  # noqa: BLE001 - reported in the report, re-raised at the end
        raise_if_interrupt(exc)
        error = f"{type(exc).__name__}: {exc}"
        tb = traceback.format_exc(limit=6)
        markdown = (f"**This section failed:** `{error}`\n\n```text\n{tb}```\n")
    return SectionOutcome(title, markdown, time.perf_counter() - t0, error)


def run_sections(
    out_dir: Path,
    sections: Sequence[tuple[str, SectionFn | str]],
    progress: bool = True,
    jobs: int = 1,
) -> list[SectionOutcome]:
    """Run ``sections``, catching each one's failure; show a tqdm bar if asked.

    With ``jobs`` > 1 the sections given by name run in that many worker processes at once,
    started in :data:`START_ORDER` (they write disjoint files, and a compiled integrator one of
    them builds is cached for all);
    sections given as callables, and every section when ``jobs`` is 1, run here in order.
    The outcomes are in the order of ``sections`` either way.
    """
    sections = list(sections)
    named = [i for i, (_, entry) in enumerate(sections) if isinstance(entry, str)]
    jobs = max(1, min(int(jobs), len(named)))
    if jobs == 1:
        named = []
    outcomes: dict[int, SectionOutcome] = {}
    bar = tqdm(total=len(sections), desc="reproduce", unit="section", disable=not progress,
               dynamic_ncols=True)
    if named:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        # spawned workers: a fork would copy this process's threads' locks mid-state
        try:
            with ProcessPoolExecutor(jobs,
                                     mp_context=multiprocessing.get_context("spawn")) as pool:
                order = {name: k for k, name in enumerate(START_ORDER)}
                named.sort(key=lambda i: order.get(str(sections[i][1]), len(order)))
                futures = {pool.submit(run_section, out_dir, *sections[i]): i for i in named}
                for fut in as_completed(futures):
                    i = futures[fut]
                    outcomes[i] = fut.result()
                    bar.set_postfix_str(sections[i][0][:40])
                    bar.update()
        except BrokenProcessPool:
            # a worker could not start (a main script a spawned process cannot import, such
            # as ``python -``) or died: the sections without an outcome run here, below
            pass
    for i, (title, entry) in enumerate(sections):
        if i in outcomes:
            continue
        bar.set_postfix_str(title[:40])
        outcomes[i] = run_section(out_dir, title, entry, progress)
        bar.update()
    bar.close()
    return [outcomes[i] for i in range(len(sections))]


def _report(outcomes: list[SectionOutcome], total_s: float, started: datetime,
            jobs: int = 1) -> str:
    from glass_guidance import __version__

    lines = [
        "# GLASS paper reproduction",
        "",
        f"Generated {started.strftime('%Y-%m-%d %H:%M:%S UTC')} by `glass reproduce` "
        f"(glass-guidance {__version__}, Python {platform.python_version()}, "
        f"{os.cpu_count()} CPU cores, {jobs} section{'s' if jobs > 1 else ''} at once) in "
        f"**{total_s:.1f} s**, every number computed in this run.",
        "",
        "How to read: *ours* = computed now by this package; *paper* = printed in "
        "the paper; *authors' code* / *errata* = the reference values of the errata page of "
        "the documentation (`docs/errata.md`) "
        "(the authors' MATLAB scripts run in GNU Octave). Differences are ours − reference. "
        "Every erratum the sections refer to (\"errata item N\") is restated in the *Errata "
        "notes* at the end.",
        "",
        "| section | status | time [s] |",
        "|---|---|---|",
    ]
    for i, o in enumerate(outcomes, 1):
        lines.append(f"| {i}. {o.title} | {'ok' if o.ok else 'FAILED'} | {o.seconds:.1f} |")
    lines.append("")
    for i, o in enumerate(outcomes, 1):
        lines += [f"## {i}. {o.title}", "", o.markdown.rstrip(), ""]
    lines += [f"## {ERRATA_HEADING}", "", errata_markdown().rstrip(), ""]
    return "\n".join(lines) + "\n"


@interrupts_outside_compiled_code()
def reproduce(
    out_dir: str | os.PathLike,
    progress: bool = True,
    sections: Sequence[tuple[str, SectionFn | str]] | None = None,
    strict: bool = True,
    jobs: int = 1,
) -> Path:
    """Regenerate the paper's tables and figures; write ``out_dir/report.md`` and ``report.html``.

    Parameters
    ----------
    out_dir : path
        Output directory (created if needed; files in it are overwritten).
    progress : bool
        Show a tqdm progress bar over the sections (and nested bars over their runs).
    sections : sequence of (title, entry), optional
        Sections to run; default :data:`SECTIONS`.
    strict : bool
        Raise :class:`ReproductionError` after writing the report if a section failed.
    jobs : int
        Sections run at once, each in its own worker process (1: in order, in this process;
        ``glass reproduce`` uses one per CPU core). The numbers do not depend on it.

    Returns
    -------
    pathlib.Path
        Path of ``report.md``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    outcomes = run_sections(out, list(SECTIONS if sections is None else sections), progress,
                            jobs)
    total = time.perf_counter() - t0
    text = _report(outcomes, total, started, jobs)
    report = write_text(text, out / "report.md")
    write_report_html(text, out)
    write_json({
        "started_utc": started.isoformat(),
        "total_seconds": total,
        "cpu_count": os.cpu_count(),
        "jobs": jobs,
        "sections": [{"title": o.title, "ok": o.ok, "seconds": o.seconds, "error": o.error}
                     for o in outcomes],
    }, out / "reproduce.json")
    failed = [o.title for o in outcomes if not o.ok]
    if failed and strict:
        raise ReproductionError(f"{len(failed)} section(s) failed: {'; '.join(failed)} "
                                f"(details in {report})")
    return report
