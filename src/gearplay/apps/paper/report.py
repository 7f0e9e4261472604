"""A small document model rendered to Markdown and to a self-contained HTML page.

Used by ``gearplay paper`` (:mod:`gearplay.apps.paper.cli`), but generic: build a
:class:`Document` from blocks (headings, paragraphs, bullet lists, tables,
figures, collapsible groups) and render it twice::

    doc = Document("Title")
    doc.heading("Results", 2)
    doc.paragraph("Measured with `gearplay paper`; **bold** and `code` work inline.")
    doc.table(["a", "b"], [[1, 2.5]])
    doc.figure("/abs/path/fig.png", "test1/fig.png", "Figure caption")
    md = doc.to_markdown()     # figures as relative links (``rel``)
    html = doc.to_html()       # figures embedded as data:image/png;base64

The HTML page has no external assets (inline CSS, embedded images, no
scripts), so it can be mailed or archived as one file. Inline markup is
limited to ``code`` and ``**bold**``; everything else is escaped.
"""

from __future__ import annotations

import base64
import html
import os
import re
from dataclasses import dataclass, field

__all__ = ["Document", "md_escape_cell"]


@dataclass
class _Block:
    kind: str
    data: dict = field(default_factory=dict)


class Document:
    """An ordered list of blocks with a title."""

    def __init__(self, title: str):
        self.title = title
        self.blocks: list[_Block] = []

    # -- building --------------------------------------------------------------
    def heading(self, text: str, level: int = 2) -> "Document":
        if not 1 <= level <= 6:
            raise ValueError(f"heading level must be 1..6, got {level}")
        self.blocks.append(_Block("heading", {"text": text, "level": level}))
        return self

    def paragraph(self, text: str) -> "Document":
        self.blocks.append(_Block("paragraph", {"text": text}))
        return self

    def bullets(self, items) -> "Document":
        self.blocks.append(_Block("bullets", {"items": [str(i) for i in items]}))
        return self

    def code(self, text: str) -> "Document":
        self.blocks.append(_Block("code", {"text": text}))
        return self

    def table(self, header, rows) -> "Document":
        header = [str(h) for h in header]
        rows = [[_cell(c) for c in r] for r in rows]
        for i, r in enumerate(rows):
            if len(r) != len(header):
                raise ValueError(f"table row {i}: {len(r)} cells for {len(header)} columns")
        self.blocks.append(_Block("table", {"header": header, "rows": rows}))
        return self

    def figure(self, path, rel: str, caption: str = "") -> "Document":
        """A PNG figure: ``path`` is read when rendering HTML, ``rel`` is the Markdown link."""
        self.blocks.append(_Block("figure", {"path": os.fspath(path), "rel": rel, "caption": caption}))
        return self

    def group(self, summary: str) -> "Document":
        """Start a collapsible group (``<details>`` in HTML, a bold line in Markdown)."""
        self.blocks.append(_Block("group", {"summary": summary}))
        return self

    def end_group(self) -> "Document":
        self.blocks.append(_Block("end_group"))
        return self

    # -- rendering -------------------------------------------------------------
    def to_markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            d = b.data
            if b.kind == "heading":
                out += ["#" * d["level"] + " " + d["text"], ""]
            elif b.kind == "paragraph":
                out += [d["text"], ""]
            elif b.kind == "bullets":
                out += [f"- {i}" for i in d["items"]] + [""]
            elif b.kind == "code":
                out += ["```", d["text"].rstrip("\n"), "```", ""]
            elif b.kind == "table":
                out.append("| " + " | ".join(md_escape_cell(h) for h in d["header"]) + " |")
                out.append("|" + "---|" * len(d["header"]))
                for r in d["rows"]:
                    out.append("| " + " | ".join(md_escape_cell(c) for c in r) + " |")
                out.append("")
            elif b.kind == "figure":
                out += [f"![{d['caption']}]({d['rel']})", ""]
                if d["caption"]:
                    out += [f"*{d['caption']}*", ""]
            elif b.kind == "group":
                out += [f"**{d['summary']}**", ""]
            elif b.kind == "end_group":
                pass
        return "\n".join(out).rstrip("\n") + "\n"

    def to_html(self) -> str:
        body = [f"<h1>{_inline(self.title)}</h1>"]
        depth = 0
        for b in self.blocks:
            d = b.data
            if b.kind == "heading":
                body.append(f"<h{d['level']}>{_inline(d['text'])}</h{d['level']}>")
            elif b.kind == "paragraph":
                body.append(f"<p>{_inline(d['text'])}</p>")
            elif b.kind == "bullets":
                body.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in d["items"]) + "</ul>")
            elif b.kind == "code":
                body.append(f"<pre>{html.escape(d['text'])}</pre>")
            elif b.kind == "table":
                head = "".join(f"<th>{_inline(h)}</th>" for h in d["header"])
                rows = "".join(
                    "<tr>" + "".join(f"<td{_cell_class(c)}>{_inline(c)}</td>" for c in r) + "</tr>" for r in d["rows"]
                )
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
            elif b.kind == "figure":
                with open(d["path"], "rb") as fh:
                    data = base64.b64encode(fh.read()).decode("ascii")
                cap = html.escape(d["caption"])
                body.append(
                    f'<figure><img alt="{cap}" src="data:image/png;base64,{data}">'
                    f"<figcaption>{_inline(d['caption'])} <code>{html.escape(d['rel'])}</code></figcaption></figure>"
                )
            elif b.kind == "group":
                body.append(f"<details><summary>{_inline(d['summary'])}</summary>")
                depth += 1
            elif b.kind == "end_group" and depth > 0:
                body.append("</details>")
                depth -= 1
        body += ["</details>"] * depth
        return (
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head>\n<body>\n"
            + "\n".join(body)
            + "\n</body></html>\n"
        )


_CSS = (
    "body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}"
    "table{border-collapse:collapse;margin:1em 0;font-size:0.88em}"
    "th,td{border:1px solid #bbb;padding:3px 6px;vertical-align:top;text-align:left}"
    "th{background:#eee}td.ok{background:#e3f4e3}td.bad{background:#f9e0e0}td.na{background:#f1f1f1}"
    "code,pre{background:#f4f4f4;font-size:0.92em}pre{padding:0.6em;overflow-x:auto}"
    "figure{margin:1em 0}img{max-width:100%}figcaption{font-size:0.85em;color:#555}"
    "details{margin:0.5em 0}summary{cursor:pointer;font-weight:600}"
)

_VERDICT_CLASS = {"reproduced": "ok", "not reproduced": "bad", "not measurable": "na"}


def _cell(c) -> str:
    if isinstance(c, float):
        return f"{c:.4g}"
    return "" if c is None else str(c)


def _cell_class(c: str) -> str:
    k = _VERDICT_CLASS.get(c)
    return f' class="{k}"' if k else ""


_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(.+?)\*\*")


def _inline(text: str) -> str:
    """Escape, then turn `code` and **bold** into tags (code spans are not re-parsed)."""
    parts = _CODE.split(str(text))
    out = []
    for i, p in enumerate(parts):
        if i % 2:
            out.append(f"<code>{html.escape(p)}</code>")
        else:
            out.append(_BOLD.sub(r"<b>\1</b>", html.escape(p)))
    return "".join(out)


def md_escape_cell(text: str) -> str:
    """A table cell for Markdown: pipes escaped, newlines folded."""
    return str(text).replace("|", "\\|").replace("\n", " ")

