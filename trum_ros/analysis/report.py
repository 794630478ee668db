"""Study output files: CSV tables, a JSON record and a static HTML summary page."""

from __future__ import annotations

import csv
import html
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Rows of equal keys as a CSV file with a header line."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]) if rows else [])
        writer.writeheader()
        writer.writerows(rows)
    return path


def json_safe(value: Any) -> Any:
    """``value`` with NaN and inf floats (in mappings and sequences too) as None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_json(path: Path, data: Mapping[str, Any]) -> Path:
    """``data`` as indented JSON (NaN and inf written as null)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(json_safe(data), indent=2) + "\n", encoding="utf-8")
    return path


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "–" if not math.isfinite(value) else f"{value:.4g}"
    return html.escape(str(value))


def html_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None) -> str:
    """An HTML table of ``rows`` (all keys, or ``columns``), numbers to 4 significant digits."""
    if not rows:
        return "<p>(no rows)</p>"
    keys = list(columns or rows[0])
    head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
    body = "".join("<tr>" + "".join(f"<td>{_cell(row.get(k, ''))}</td>" for k in keys) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
          "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #bbb;padding:3px 8px;"
          "text-align:right}th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}"
          "pre{background:#f6f6f6;padding:0.6em;overflow-x:auto}")


def write_summary_page(path: Path, title: str, intro: str, sections: Sequence[tuple[str, str]],
                       images: Sequence[Path], command: str) -> Path:
    """A self-contained HTML page: intro, sections of (heading, HTML body), figures, the command.

    Parameters
    ----------
    path : the ``index.html`` to write; images are linked relative to its folder.
    title : page heading.
    intro : a paragraph of plain text (escaped).
    sections : (heading, HTML) pairs, e.g. from :func:`html_table`.
    images : PNGs to show, in order.
    command : the command line that produced the study.
    """
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1><p>{html.escape(intro)}</p>"]
    for heading, body in sections:
        parts.append(f"<h2>{html.escape(heading)}</h2>{body}")
    if images:
        parts.append("<h2>Figures</h2>")
        for image in images:
            rel = image.relative_to(path.parent) if image.is_relative_to(path.parent) else image
            parts.append(f"<p><img src='{html.escape(str(rel))}' alt='{html.escape(image.stem)}'></p>")
    parts.append(f"<h2>Command</h2><pre>{html.escape(command)}</pre></body></html>")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts) + "\n", encoding="utf-8")
    return path
