"""HTML report of a scenario benchmark: the table (ours beside the thesis) and the plots."""

from __future__ import annotations

import html
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["COLUMNS", "format_row", "highest_safe_speed", "sweep_table", "write_html"]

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


def highest_safe_speed(runs: Sequence[dict[str, Any]]) -> float | None:
    """Highest speed up to which every slower run kept min separation ≥ 0 (None: not even the first).

    A run counts as safe when its separation at the samples and, when measured, between the
    samples (``min_distance_between_samples_m``) are both ≥ 0.
    """
    best = None
    for r in sorted(runs, key=lambda r: r["speed_mm_s"] or 0.0):
        d = min(r["min_distance_m"], r.get("min_distance_between_samples_m", np.inf))
        if d < 0.0:
            break
        best = r["speed_mm_s"]
    return best


def sweep_table(
    rows: Sequence[dict[str, Any]], scenario: str, controllers: Sequence[str]
) -> dict[str, Any]:
    """The runs of ``scenario`` as one speed sweep, ``controllers`` side by side (JSON-ready).

    Returns ``{"scenario", "delay_samples", "controllers", "rows": [{"speed_mm_s", <ctrl>:
    {min_distance_mm, min_distance_between_samples_mm, reached, normalized_time, fallbacks,
    step_p50_ms, limit_violations}}], "highest_safe": {ctrl: speed or None}}``.
    """
    runs = [r for r in rows if r["scenario"] == scenario and r["controller"] in controllers]
    speeds = sorted({r["speed_mm_s"] or 0.0 for r in runs})
    delays = sorted({r["delay_samples"] for r in runs})
    out_rows = []
    for v in speeds:
        row: dict[str, Any] = {"speed_mm_s": v}
        for r in runs:
            if (r["speed_mm_s"] or 0.0) != v:
                continue
            between = r.get("min_distance_between_samples_m", r["min_distance_m"])
            row[r["controller"]] = {
                "min_distance_mm": r["min_distance_m"] * 1e3,
                "min_distance_between_samples_mm": between * 1e3,
                "reached": r["reached"],
                "normalized_time": r["normalized_time"],
                "fallbacks": r.get("fallbacks", 0),
                "step_p50_ms": r["step_time_p50_s"] * 1e3,
                "limit_violations": r["limit_violations"],
            }
        out_rows.append(row)
    present = [c for c in controllers if any(r["controller"] == c for r in runs)]
    return {
        "scenario": scenario,
        "delay_samples": delays[0] if len(delays) == 1 else delays,
        "controllers": present,
        "rows": out_rows,
        "highest_safe": {
            c: highest_safe_speed([r for r in runs if r["controller"] == c]) for c in present
        },
    }


def _sweep_html(sweep: dict[str, Any]) -> list[str]:
    ctrls = sweep["controllers"]
    lines = [
        f"<h2>Speed sweep: {html.escape(sweep['scenario'])}, τd = "
        f"{html.escape(str(sweep['delay_samples']))}</h2>",
        "<p>Per controller: min separation in mm at the control samples (between samples, "
        "joints and spheres interpolated) / normalized time / fallbacks. Red: separation "
        "&lt; 0.</p>",
        "<table><tr><th>speed (mm/s)</th>"
        + "".join(f"<th>{html.escape(c)}</th>" for c in ctrls)
        + "</tr>",
    ]
    for row in sweep["rows"]:
        cells = []
        for c in ctrls:
            r = row.get(c)
            if r is None:
                cells.append("<td>—</td>")
                continue
            d = min(r["min_distance_mm"], r["min_distance_between_samples_mm"])
            nt = "not reached" if r["normalized_time"] is None else f"{r['normalized_time']:.2f}"
            cls = " class='badcell'" if d < 0 else ""
            cells.append(
                f"<td{cls}>{r['min_distance_mm']:.1f} ({r['min_distance_between_samples_mm']:.1f})"
                f" / {nt} / {r['fallbacks']}</td>"
            )
        lines.append(f"<tr><td>{row['speed_mm_s']:.0f}</td>" + "".join(cells) + "</tr>")
    best = [
        "—" if sweep["highest_safe"][c] is None else f"{sweep['highest_safe'][c]:.0f}"
        for c in ctrls
    ]
    lines.append(
        "<tr><th>highest safe</th>" + "".join(f"<th>{b}</th>" for b in best) + "</tr></table>"
    )
    return lines


def write_html(
    rows: Sequence[dict[str, Any]],
    path: str | Path,
    *,
    title: str = "hrc bench thesis",
    plots: dict[int, list[Path]] | None = None,
    meta: dict[str, Any] | None = None,
    sweep: dict[str, Any] | None = None,
) -> Path:
    """Write the table (one line per run: ours / thesis), the speed sweep and the plots."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = [
        "scenario",
        "robot",
        "controller",
        "speed (mm/s)",
        "τd",
        "violations",
        "fallbacks",
        *(c[0] for c in COLUMNS),
    ]
    lines = [
        f"<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;font-size:13px} table{border-collapse:collapse}"
        " td,th{border:1px solid #ccc;padding:2px 6px} tr.bad td{background:#fdd}"
        " td.badcell{background:#fdd}"
        " img{max-width:48%;margin:2px}</style></head><body>",
        f"<h1>{html.escape(title)}</h1><p>Each cell: <b>ours / thesis</b> (thesis Table 5.5 and "
        "the speed table; — = not reported). Red rows: min distance &lt; 0.</p>",
    ]
    if meta:
        shown = {k: v for k, v in meta.items() if k != "headon_sweep"}
        lines.append(
            "<pre>" + html.escape("\n".join(f"{k}: {v}" for k, v in shown.items())) + "</pre>"
        )
    if sweep and sweep.get("rows"):
        lines.extend(_sweep_html(sweep))
        lines.append("<h2>All runs</h2>")
    lines.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>")
    for i, m in enumerate(rows):
        cells = [
            m["scenario"],
            m["robot"],
            m["controller"],
            _fmt(m.get("speed_mm_s"), 0),
            str(m["delay_samples"]),
            str(m["limit_violations"]),
            str(m.get("fallbacks", 0)),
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
