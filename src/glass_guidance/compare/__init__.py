"""``glass compare``: every selected law on the same vehicle, curve and starts.

Modules: :mod:`.spec` (the validated compare file), :mod:`.runner` (gains, simulation, tidy
table), :mod:`.summary` (Markdown). The baseline laws' scenario-file sections are in
:mod:`glass_guidance.io.law_specs`; figures live in :mod:`glass_guidance.plots.compare`.
"""

from __future__ import annotations

from typing import Any

__all__ = ["CompareSpec", "load_compare", "parse_compare", "run_compare", "CompareResult",
           "write_compare", "summary_markdown"]


def __getattr__(name: str) -> Any:  # lazy: keep `import glass_guidance.compare` light
    if name in ("CompareSpec", "load_compare", "parse_compare"):
        from glass_guidance.compare import spec

        return getattr(spec, name)
    if name in ("run_compare", "CompareResult", "write_compare"):
        from glass_guidance.compare import runner

        return getattr(runner, name)
    if name == "summary_markdown":
        from glass_guidance.compare.summary import summary_markdown

        return summary_markdown
    raise AttributeError(name)
