"""Regenerate the module table of docs/design.md: every module of src/icubkin, its length, its docstring's first line.

Run from the repository root: ``python docs/tools/module_table.py``.
"""

from __future__ import annotations

import ast
import datetime
import pathlib
import re

ROOT = pathlib.Path("src/icubkin")
DESIGN = pathlib.Path("docs/design.md")
HEADER = "| module | lines | what it holds |"


def rows() -> tuple[list[str], int]:
    out, total = [], 0
    for p in sorted(ROOT.rglob("*.py")):
        text = p.read_text()
        n = len(text.splitlines())
        total += n
        doc = (ast.get_docstring(ast.parse(text)) or "").strip()
        first = doc.splitlines()[0] if doc else ""
        first = (first[:92] + "...") if len(first) > 95 else first
        out.append(f"| `{p.relative_to(ROOT).as_posix()}` | {n} | {first.replace('|', chr(92) + '|')} |")
    return out, total


def main() -> None:
    table, total = rows()
    lines = DESIGN.read_text().splitlines()
    start = lines.index(HEADER) + 2
    end = start
    while end < len(lines) and lines[end].startswith("| `"):
        end += 1
    lines[start:end] = table
    text = "\n".join(lines) + "\n"
    today = datetime.date.today().isoformat()
    text = re.sub(
        r"Every module of `src/icubkin` with its length on [0-9-]+ \(\d+ modules, \d+ lines;",
        f"Every module of `src/icubkin` with its length on {today} ({len(table)} modules, {total} lines;",
        text,
    )
    DESIGN.write_text(text)
    print(f"{DESIGN}: {len(table)} modules, {total} lines")


if __name__ == "__main__":
    main()
