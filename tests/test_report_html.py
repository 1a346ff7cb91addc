"""report.html: one self-contained page (every figure embedded, no link leaves it), tables as
HTML tables, every erratum mention linked to its note."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from glass_guidance.reproduce import reproduce
from glass_guidance.reproduce._common import md_table, save_figure
from glass_guidance.reproduce.errata_notes import ERRATA_NOTES
from glass_guidance.reproduce.report_html import link_errata, markdown_to_html, report_page


class _Page(HTMLParser):
    """Every tag's attributes, the ids, and the text of table cells."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.ids: set[str] = set()
        self.cells: list[str] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if a.get("id"):
            self.ids.add(a["id"])
        if tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.cells.append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _parse(page: str) -> _Page:
    p = _Page()
    p.feed(page)
    p.close()
    return p


def _check_self_contained(page: str) -> _Page:
    """No external resource or link: src only data: URIs, href only in-page anchors that
    exist; no script, no <link>, no url(...) in the style."""
    p = _parse(page)
    for tag, attrs in p.tags:
        assert tag not in ("script", "link", "iframe", "object", "embed"), tag
        for key in ("src", "href", "srcset", "data", "action", "poster"):
            val = attrs.get(key)
            if val is None:
                continue
            if key == "src":
                assert val.startswith("data:image/"), val[:60]
            elif key == "href":
                assert val.startswith("#"), val
                assert val[1:] in p.ids, f"anchor {val} has no target"
            else:
                raise AssertionError(f"{tag} has {key}={val[:60]!r}")
    assert "url(" not in page and "@import" not in page
    return p


def _figure() -> Figure:
    fig = Figure(figsize=(2, 1.5))
    fig.subplots().plot(np.arange(5), np.arange(5) ** 2)
    return fig


def _section(out_dir: Path, progress: bool) -> str:
    import pandas as pd

    fig1 = save_figure(_figure(), out_dir, "one", "first figure")
    fig2 = save_figure(_figure(), out_dir, "two", "second figure, Ω in [0, 600] rad/s")
    tab = md_table(pd.DataFrame({"case": ["a", "b"], "T [s]": [1.5, 2.25],
                                 "note": ["errata item 3", "errata items 2, 5"],
                                 "bar": ["x | y", "z"]}))
    return ("Text with *emphasis*, **bold**, `code`, a [link](https://example.org) and "
            "errata item 1.\n\n" + tab + "\n" + fig1 + "\n" + fig2)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep")
    reproduce(out, progress=False, sections=[("Fake section", _section),
                                              ("Table 1 — initial conditions", "table1")])
    return out, (out / "report.html").read_text(encoding="utf-8")


def test_report_html_is_self_contained_and_embeds_every_figure(built):
    out, page = built
    p = _check_self_contained(page)
    imgs = [a["src"] for t, a in p.tags if t == "img"]
    figures = sorted((out / "figures").glob("*.png"))
    assert len(figures) == 2 and len(imgs) == len(figures)
    for f in figures:  # each figure's own bytes are in the page
        assert "data:image/png;base64," + base64.b64encode(f.read_bytes()).decode() in imgs
    assert "https://example.org" not in re.sub(r"<code>[^<]*</code>", "", page)


def test_tables_are_html_tables_and_errata_rows_link_to_their_notes(built):
    _, page = built
    p = _parse(page)
    assert page.count("<table>") >= 3  # status, fake section, Table 1
    assert "x | y" in p.cells  # an escaped pipe stays inside its cell
    for n in ERRATA_NOTES:
        assert f"errata-{n}" in p.ids
    # the row notes link to the anchors (Table 1's rows refer to erratum 4)
    for n in (2, 3, 4, 5):
        assert f'href="#errata-{n}"' in page
    # each note links back to the sections that refer to it
    note3 = page[page.index('id="errata-3"'):]
    assert 'Referred to in: <a href="#s-1-fake-section">' in note3[:400]


def test_link_errata_forms():
    assert link_errata("see errata items 2, 5 and erratum 3") == (
        'see errata items <a class="errata" href="#errata-2">2</a>, '
        '<a class="errata" href="#errata-5">5</a> and erratum '
        '<a class="errata" href="#errata-3">3</a>')
    assert link_errata("<code>errata item 1</code>") == "<code>errata item 1</code>"


def test_missing_figure_is_reported_not_linked(tmp_path):
    html_ = markdown_to_html("![gone](figures/nope.png)\n", tmp_path)
    assert "figure missing: figures/nope.png" in html_ and "<img" not in html_
    page = report_page("# t\n\n## A\n\ntext\n", tmp_path)
    _check_self_contained(page)
