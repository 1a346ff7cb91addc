"""``report.html``: the reproduction report as one self-contained page.

The page is rendered from the same Markdown as ``report.md`` (the subset the sections write:
headings, paragraphs, pipe tables, bullet lists, fenced code, images, ``**bold**``, ``*italic*``,
```code```), with

* every figure embedded as a base64 PNG (``data:`` URI), tables as HTML tables;
* every mention of an erratum ("errata item 3", "errata items 2, 5", "erratum 3") — in text and in
  table rows — linked to its note in the closing *Errata notes* section (in-page anchors);
* a table of contents; no script, no external style sheet, font or image, and no link that
  leaves the page, so it opens from the file system in a browser without a server.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Iterable
from pathlib import Path

from glass_guidance.io.writers import write_text
from glass_guidance.reproduce.errata_notes import errata_anchor

__all__ = ["markdown_to_html", "report_page", "write_report_html", "link_errata",
           "embedded_files"]

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;
 max-width:1200px;margin:0 auto;padding:1.5em 2em;line-height:1.45;color:#1b1b1b}
h1{border-bottom:2px solid #444;padding-bottom:.2em}
h2{border-bottom:1px solid #bbb;padding-bottom:.15em;margin-top:2.2em}
table{border-collapse:collapse;margin:.8em 0 1.2em;font-size:.86em;display:block;
 overflow-x:auto;max-width:100%}
th,td{border:1px solid #c8c8c8;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#eef1f5}
tr:nth-child(even) td{background:#fafafa}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
figure{margin:1em 0}
figure img{max-width:100%;height:auto;border:1px solid #ddd}
code{background:#f2f2f2;padding:0 .2em;border-radius:3px}
pre{background:#f6f6f6;padding:.7em;overflow-x:auto}
a.errata{background:#fff4d6;border-radius:3px;padding:0 .15em}
:target{background:#fff4d6}
nav{background:#f7f7f9;border:1px solid #ddd;padding:.5em 1.2em;margin:1em 0}
.missing{color:#b00020;font-weight:bold}
.back{font-size:.85em;color:#555}
"""

_NUM = re.compile(r"^[−+\-]?\d[\d.,]*(e[−+\-]?\d+)?( ?%)?$")
_ERRATA = re.compile(r"\b(errata items?|erratum)(\s+)(\d+(?:(?:,\s*|\s+and\s+)\d+)*)",
                     re.IGNORECASE)
_IMAGE = re.compile(r"^!\[(.*)\]\(([^()\s]+)\)\s*$")  # the alt text may hold brackets


def _slug(text: str) -> str:
    s = re.sub(r"[^\w]+", "-", text.lower(), flags=re.UNICODE).strip("-")
    return s or "section"


def link_errata(escaped: str) -> str:
    """Link every erratum mention of HTML-escaped text to its note (``#errata-N``).

    ``"errata items 2, 5"`` becomes one link per number. Text inside ``<code>`` is untouched.
    """
    def repl(m: re.Match[str]) -> str:
        nums = re.sub(r"\d+", lambda d: f'<a class="errata" href="#{errata_anchor(int(d[0]))}">'
                      f"{d[0]}</a>", m.group(3))
        return f"{m.group(1)}{m.group(2)}{nums}"

    parts = re.split(r"(<code>.*?</code>)", escaped)
    return "".join(p if p.startswith("<code>") else _ERRATA.sub(repl, p) for p in parts)


def _inline(text: str) -> str:
    """Inline Markdown of one line/cell -> HTML (escaped; no link leaves the page)."""
    out = []
    for k, part in enumerate(re.split(r"(`[^`]+`)", text)):
        if k % 2:
            out.append(f"<code>{html.escape(part[1:-1])}</code>")
            continue
        s = html.escape(part.replace("\\|", "|"), quote=False)
        s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
        s = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<em>\1</em>", s)

        def link(m: re.Match[str]) -> str:
            label, target = m.group(1), m.group(2)
            if target.startswith("#"):
                return f'<a href="{html.escape(target)}">{label}</a>'
            return f"{label} (<code>{html.escape(target)}</code>)"  # never leaves the page

        s = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", link, s)
        out.append(s)
    return link_errata("".join(out))


def _cells(line: str) -> list[str]:
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    return [c.strip() for c in re.split(r"(?<!\\)\|", body)]


def _table(lines: list[str]) -> str:
    head = _cells(lines[0])
    rows = [_cells(ln) for ln in lines[2:]] if len(lines) > 1 and set(
        lines[1].replace("|", "").strip()) <= set("-: ") else [_cells(ln) for ln in lines[1:]]
    out = ["<table>", "<thead><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head)
           + "</tr></thead>", "<tbody>"]
    for r in rows:
        tds = []
        for c in r:
            cls = ' class="num"' if _NUM.match(c) else ""
            tds.append(f"<td{cls}>{_inline(c)}</td>")
        out.append("<tr>" + "".join(tds) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _image(alt: str, src: str, base: Path) -> str:
    path = (base / src) if not Path(src).is_absolute() else Path(src)
    if src.startswith(("http:", "https:", "data:")) or not path.is_file():
        return (f'<p class="missing">figure missing: {html.escape(src)}</p>')
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    mime = "image/png" if path.suffix.lower() == ".png" else "image/svg+xml" \
        if path.suffix.lower() == ".svg" else "image/jpeg"
    return (f'<figure><img alt="{html.escape(alt)}" data-file="{html.escape(src)}" '
            f'src="data:{mime};base64,{data}"></figure>')


def markdown_to_html(md: str, base: Path, ids: dict[str, str] | None = None) -> str:
    """Render report Markdown as an HTML fragment; images under ``base`` are embedded.

    Parameters
    ----------
    md : str
        Markdown in the subset the report sections write.
    base : path
        Directory that relative image paths are resolved against.
    ids : dict, optional
        Heading text -> anchor id to use (others get a slug of their text).
    """
    ids = dict(ids or {})
    used: set[str] = set()
    lines = md.splitlines()
    out: list[str] = []
    para: list[str] = []

    def flush() -> None:
        if para:
            out.append("<p>" + _inline(" ".join(para)) + "</p>")
            para.clear()

    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if stripped.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(lines[i + 1:j])) + "</code></pre>")
            i = j + 1
            continue
        m = re.match(r"^(#{1,6})\s+(.*)$", stripped)
        if m:
            flush()
            level, text = len(m.group(1)), m.group(2).strip()
            hid = ids.get(text) or _slug(text)
            while hid in used:
                hid += "-x"
            used.add(hid)
            inner = html.escape(text) if hid.startswith("errata-") else _inline(text)
            out.append(f'<h{level} id="{hid}">{inner}</h{level}>')
            i += 1
            continue
        if stripped.startswith("|"):
            flush()
            j = i
            while j < len(lines) and lines[j].strip().startswith("|"):
                j += 1
            out.append(_table(lines[i:j]))
            i = j
            continue
        im = _IMAGE.match(stripped)
        if im:
            flush()
            out.append(_image(im.group(1), im.group(2), base))
            i += 1
            continue
        if re.match(r"^[-*]\s+", stripped):
            flush()
            items = []
            while i < len(lines) and re.match(r"^[-*]\s+", lines[i].strip()):
                items.append("<li>" + _inline(re.sub(r"^[-*]\s+", "", lines[i].strip()))
                             + "</li>")
                i += 1
            out.append("<ul>" + "".join(items) + "</ul>")
            continue
        if not stripped:
            flush()
        else:
            para.append(stripped)
        i += 1
    flush()
    return "\n".join(out)


def _mentions(md: str) -> dict[int, list[str]]:
    """Errata item -> titles of the ``##`` sections that mention it (in order)."""
    found: dict[int, list[str]] = {}
    section = ""
    for line in md.splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
        for m in _ERRATA.finditer(line):
            for n in re.findall(r"\d+", m.group(3)):
                lst = found.setdefault(int(n), [])
                if section and section not in lst:
                    lst.append(section)
    return found


def report_page(md: str, base: Path, title: str = "GLASS paper reproduction",
                errata_heading: str = "Errata notes") -> str:
    """The whole page: table of contents, body, and back-links under each errata note.

    The ``##`` section ``errata_heading`` of ``md`` holds the notes (``### Errata item N — …``);
    each note gets the anchor ``errata-N`` and a list of the sections that refer to it.
    """
    heads = [h[3:].strip() for h in md.splitlines() if h.startswith("## ")]
    ids = {h: f"s-{_slug(h)}" for h in heads}
    notes = re.findall(r"^### (Errata item (\d+)\b.*)$", md, flags=re.MULTILINE)
    ids.update({text: errata_anchor(int(n)) for text, n in notes})
    mentions = _mentions(md.split(f"## {errata_heading}")[0])
    body = markdown_to_html(md, base, ids)
    for _text, n in notes:  # back-links from each note to where it is used
        refs = mentions.get(int(n), [])
        if refs:
            links = ", ".join(f'<a href="#{ids[r]}">{html.escape(r)}</a>' for r in refs)
            anchor = f'<h3 id="{errata_anchor(int(n))}">'
            k = body.find(anchor)
            end = body.find("</h3>", k) + len("</h3>")
            body = body[:end] + f'\n<p class="back">Referred to in: {links}</p>' + body[end:]
    toc = "".join(f'<li><a href="#{ids[h]}">{html.escape(h)}</a></li>' for h in heads)
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            f"{_with_toc(body, toc)}\n</body>\n</html>\n")


def _with_toc(body: str, toc: str) -> str:
    """``body`` with the table of contents after its first ``<h1>`` (at the top without one)."""
    nav = f"<nav><strong>Contents</strong><ol>{toc}</ol></nav>"
    k = body.find("</h1>")
    return nav + "\n" + body if k < 0 else body[:k + 5] + "\n" + nav + body[k + 5:]


def write_report_html(md: str, out_dir: Path, name: str = "report.html") -> Path:
    """Write ``out_dir/name`` from the report Markdown ``md`` (images relative to ``out_dir``)."""
    out = Path(out_dir)
    return write_text(report_page(md, out), out / name)


def embedded_files(page: str) -> Iterable[str]:
    """Relative paths of the figures embedded in ``page`` (from their ``data-file`` tags)."""
    return re.findall(r'data-file="([^"]+)"', page)
