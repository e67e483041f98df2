"""The report as a list of blocks, and its two writers: one self-contained HTML page and Markdown.

A page is a list of blocks (:class:`Heading`, :class:`Para`, :class:`Table`,
:class:`Figure`, :class:`Pre`, :class:`Bullets`) written twice: :func:`to_html`
(one self-contained file, the figures embedded as ``data:image/png;base64``, no
external reference) and :func:`to_markdown` (the figures as
``figures/<name>.png`` beside it). Inline ``**bold**`` and ```code``` are the
only markup inside the text.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field

__all__ = ["Heading", "Para", "Table", "Figure", "Pre", "Bullets", "Block", "to_html", "to_markdown"]


# --- the blocks ----------------------------------------------------------------------------------
@dataclass
class Heading:
    level: int
    text: str
    anchor: str = ""


@dataclass
class Para:
    text: str
    kind: str = "p"  # "p", "finding", "seed", "note"


@dataclass
class Table:
    header: list
    rows: list
    caption: str = ""


@dataclass
class Figure:
    name: str
    caption: str
    png: bytes = field(repr=False, default=b"")


@dataclass
class Pre:
    text: str


@dataclass
class Bullets:
    items: list


#: One block of a page.
Block = Heading | Para | Table | Figure | Pre | Bullets


# --- the writers ---------------------------------------------------------------------------------
_CSS = """
body{font-family:-apple-system,'Segoe UI',Roboto,'DejaVu Sans',Helvetica,Arial,sans-serif;max-width:1180px;
margin:2em auto;padding:0 1.2em;color:#1b1b1b;line-height:1.5;background:#fff}
h1{font-size:1.7em;border-bottom:3px solid #1d3f73;padding-bottom:.3em;color:#1d3f73}
h2{font-size:1.3em;margin-top:2.2em;border-bottom:1px solid #ccd;padding-bottom:.2em;color:#1d3f73}
h3{font-size:1.08em;margin-top:1.5em}
table{border-collapse:collapse;margin:.8em 0 1.4em;font-size:.82em;display:block;overflow-x:auto}
th,td{border:1px solid #d5d8e0;padding:.3em .5em;vertical-align:top;text-align:left}
th{background:#eef2f8} tr:nth-child(even) td{background:#fafbfd}
caption{caption-side:top;text-align:left;font-style:italic;color:#444;padding:.2em 0}
figure{margin:1.2em 0 1.8em;text-align:center} figure img{max-width:100%;height:auto;border:1px solid #e4e6ea}
figcaption{font-size:.88em;color:#444;margin-top:.3em}
pre{background:#f6f8fa;border:1px solid #e1e4e8;padding:.8em;overflow-x:auto;font-size:.78em;line-height:1.35}
code{background:#f2f4f7;padding:0 .2em;border-radius:3px}
.finding{background:#eef8ee;border-left:5px solid #2ca02c;padding:.6em .9em;margin:1em 0}
.seed{background:#fff8e6;border-left:5px solid #f2c200;padding:.6em .9em;margin:1em 0;font-style:italic}
.note{color:#555;font-size:.9em}
nav{background:#f4f6fa;padding:.6em 1em;border-radius:6px;font-size:.9em} nav a{margin-right:1em}
"""


def _inline_html(text: str) -> str:
    t = html.escape(text, quote=False)
    t = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", t)
    t = re.sub(r"`(.+?)`", r"<code>\1</code>", t)
    return t


def to_html(blocks, pngs: dict) -> str:
    """One self-contained HTML page: inline CSS, figures as data: URIs, no external reference."""
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
    ]
    title = next((b.text for b in blocks if isinstance(b, Heading) and b.level == 1), "report")
    out.append(f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>")
    nav = [b for b in blocks if isinstance(b, Heading) and b.level == 2 and b.anchor]
    for b in blocks:
        if isinstance(b, Heading):
            anchor = f' id="{b.anchor}"' if b.anchor else ""
            out.append(f"<h{b.level}{anchor}>{_inline_html(b.text)}</h{b.level}>")
            if b.level == 1 and nav:
                out.append(
                    "<nav>" + " ".join(f'<a href="#{h.anchor}">{_inline_html(h.text)}</a>' for h in nav) + "</nav>"
                )
        elif isinstance(b, Para):
            cls = f' class="{b.kind}"' if b.kind != "p" else ""
            lead = "<strong>The seed:</strong> " if b.kind == "seed" else ""
            out.append(f"<p{cls}>{lead}{_inline_html(b.text)}</p>")
        elif isinstance(b, Bullets):
            out.append("<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in b.items) + "</ul>")
        elif isinstance(b, Pre):
            out.append(f"<pre>{html.escape(b.text, quote=False)}</pre>")
        elif isinstance(b, Table):
            cap = f"<caption>{_inline_html(b.caption)}</caption>" if b.caption else ""
            head = "".join(f"<th>{_inline_html(str(h))}</th>" for h in b.header)
            body = "".join(
                "<tr>" + "".join(f"<td>{_inline_html(str(c))}</td>" for c in row) + "</tr>" for row in b.rows
            )
            out.append(f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif isinstance(b, Figure):
            data = base64.b64encode(pngs[b.name]).decode("ascii")
            out.append(
                f'<figure id="fig-{b.name}"><img src="data:image/png;base64,{data}" '
                f'alt="{html.escape(b.caption)}"><figcaption>{_inline_html(b.caption)}</figcaption></figure>'
            )
    out.append("</body></html>")
    return "\n".join(out)


def _md_cell(c) -> str:
    return str(c).replace("|", "\\|").replace("\n", "<br>")


def to_markdown(blocks, figdir: str = "figures") -> str:
    """The same content as Markdown, the figures as ``figdir/<name>.png`` links."""
    out = []
    for b in blocks:
        if isinstance(b, Heading):
            out.append("#" * b.level + " " + b.text)
        elif isinstance(b, Para):
            prefix = "> " if b.kind in ("finding", "seed") else ""
            lead = "**The seed:** " if b.kind == "seed" else ""
            out.append(prefix + lead + b.text)
        elif isinstance(b, Bullets):
            out.append("\n".join(f"- {i}" for i in b.items))
        elif isinstance(b, Pre):
            out.append("```\n" + b.text + "\n```")
        elif isinstance(b, Table):
            lines = []
            if b.caption:
                lines.append(f"*{b.caption}*\n")
            lines.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
            lines.append("|" + "---|" * len(b.header))
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in b.rows]
            out.append("\n".join(lines))
        elif isinstance(b, Figure):
            out.append(f"![{b.caption}]({figdir}/{b.name}.png)\n\n*{b.caption}*")
    return "\n\n".join(out) + "\n"
