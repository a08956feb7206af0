"""HTML report of a scenario benchmark: the table (ours beside the thesis) and the plots."""

from __future__ import annotations

import html
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["COLUMNS", "format_row", "write_html"]

#: (title, metrics key, formatter) of the table, ours next to the thesis's number.
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("normalized time", "normalized_time", "normalized_time"),
    ("compute (s)", "compute_time_s", "compute_time_s"),
    ("min distance (mm)", "min_distance_m", "min_distance_mm"),
    ("position error (mm)", "position_error_m", "position_error_mm"),
    ("orientation error (deg)", "orientation_error_rad", "orientation_error_deg"),
)
_SCALE = {
    "min_distance_m": 1e3,
    "position_error_m": 1e3,
    "orientation_error_rad": 57.29577951308232,
}


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}f}" if abs(v) < 1e4 else f"{v:.3g}"
    return str(v)


def format_row(m: dict[str, Any]) -> dict[str, str]:
    """Our value and the thesis's value per column, as strings (units as in COLUMNS)."""
    ref = m.get("reference") or {}
    out = {}
    for title, key, ref_key in COLUMNS:
        ours = m.get(key)
        if ours is not None and key in _SCALE:
            ours = ours * _SCALE[key]
        if key == "normalized_time" and not m.get("reached"):
            ours_s = f"not reached ({m.get('simulated_time_s', 0) / m.get('duration_s', 1):.2f})"
        else:
            ours_s = _fmt(ours, 3 if key == "compute_time_s" else 2)
        out[title] = f"{ours_s} / {_fmt(ref.get(ref_key))}"
    return out


def write_html(
    rows: Sequence[dict[str, Any]],
    path: str | Path,
    *,
    title: str = "hrc bench thesis",
    plots: dict[int, list[Path]] | None = None,
    meta: dict[str, Any] | None = None,
) -> Path:
    """Write the table (one line per run: ours / thesis) and the plots of selected rows."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = [
        "scenario",
        "robot",
        "controller",
        "speed (mm/s)",
        "τd",
        "violations",
        *(c[0] for c in COLUMNS),
    ]
    lines = [
        f"<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;font-size:13px} table{border-collapse:collapse}"
        " td,th{border:1px solid #ccc;padding:2px 6px} tr.bad td{background:#fdd}"
        " img{max-width:48%;margin:2px}</style></head><body>",
        f"<h1>{html.escape(title)}</h1><p>Each cell: <b>ours / thesis</b> (thesis Table 5.5 and "
        "the speed table; — = not reported). Red rows: min distance &lt; 0.</p>",
    ]
    if meta:
        lines.append(
            "<pre>" + html.escape("\n".join(f"{k}: {v}" for k, v in meta.items())) + "</pre>"
        )
    lines.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>")
    for i, m in enumerate(rows):
        cells = [
            m["scenario"],
            m["robot"],
            m["controller"],
            _fmt(m.get("speed_mm_s"), 0),
            str(m["delay_samples"]),
            str(m["limit_violations"]),
            *format_row(m).values(),
        ]
        cls = " class='bad'" if (m.get("min_distance_m") or 0) < 0 else ""
        anchor = (
            f"<a href='#run{i}'>{html.escape(cells[0])}</a>"
            if plots and i in plots
            else html.escape(cells[0])
        )
        lines.append(
            f"<tr{cls}><td>{anchor}</td>"
            + "".join(f"<td>{html.escape(c)}</td>" for c in cells[1:])
            + "</tr>"
        )
    lines.append("</table>")
    for i, pngs in (plots or {}).items():
        m = rows[i]
        lines.append(
            f"<h3 id='run{i}'>{html.escape(m['scenario'])} · {html.escape(m['controller'])} · "
            f"{_fmt(m.get('speed_mm_s'), 0)} mm/s · τd = {m['delay_samples']}</h3>"
        )
        for p in pngs:
            rel = os.path.relpath(p, path.parent)
            lines.append(f"<img src='{html.escape(rel)}'>")
    lines.append("</body></html>")
    path.write_text("\n".join(lines))
    return path
