"""MkDocs hook: ``<!-- api: PACKAGE -->`` in a reference page renders every public module of
PACKAGE that the page does not already list.

A module is public when its name has no leading underscore and it declares ``__all__``. The
page's own ``::: module`` lines keep their order and options; the placeholder appends the rest,
so a module added to the package appears in the API reference without editing the docs.
"""

from __future__ import annotations

import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
PLACEHOLDER = re.compile(r"^<!-- api: ([\w.]+) -->$", flags=re.MULTILINE)


def public_modules(package: str) -> list[str]:
    """Dotted names of the public modules directly inside ``package`` (sorted)."""
    folder = SRC.joinpath(*package.split("."))
    out = []
    for path in sorted(folder.glob("*.py")):
        if path.name.startswith("_"):
            continue
        if re.search(r"^__all__\s*[:=]", path.read_text(encoding="utf-8"), flags=re.MULTILINE):
            out.append(f"{package}.{path.stem}")
    return out


def on_page_markdown(markdown: str, page, config, files) -> str:  # noqa: ARG001 - hook API
    """Expand the placeholders of one page."""
    listed = set(re.findall(r"^::: ([\w.]+)", markdown, flags=re.MULTILINE))

    def expand(match: re.Match) -> str:
        names = [m for m in public_modules(match.group(1)) if m not in listed]
        return "\n\n".join(f"::: {m}" for m in names)

    return PLACEHOLDER.sub(expand, markdown)
