"""Shared benchmark helpers: timing statistics and the one JSON shape of every ``hrc bench``.

Shape: ``{"machine": {...}, "results": [{"name": str, "median_s": float, "p99_s": float,
"n": int, ...}, ...]}``. Medians and p99 only: this machine is shared and noisy.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def machine_info() -> dict[str, Any]:
    """Facts about the machine the benchmark ran on."""
    info: dict[str, Any] = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "numpy": np.__version__,
        "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    try:
        load1, _, _ = os.getloadavg()
        info["loadavg_1min"] = load1
    except OSError:
        pass
    return info


def stats(samples_s: Sequence[float], name: str, **extra: Any) -> dict[str, Any]:
    """Summarize per-call times (s) as one result row: median, p99, max, n."""
    arr = np.asarray(samples_s, dtype=float)
    if arr.size == 0:
        raise ValueError(f"benchmark {name!r} has no samples")
    row: dict[str, Any] = {
        "name": name,
        "median_s": float(np.median(arr)),
        "p99_s": float(np.percentile(arr, 99)),
        "max_s": float(arr.max()),
        "n": int(arr.size),
    }
    row.update(extra)
    return row


def time_calls(
    fn: Callable[[], object], n: int, name: str, *, warmup: int = 10, batch: int = 1, **extra: Any
) -> dict[str, Any]:
    """Time ``fn`` ``n`` times (each sample is ``batch`` calls, divided back) after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    samples = []
    clock = time.perf_counter
    for _ in range(n):
        t0 = clock()
        for _ in range(batch):
            fn()
        samples.append((clock() - t0) / batch)
    return stats(samples, name, batch=batch, **extra)


def write_report(
    results: list[dict[str, Any]], path: str | Path | None, **meta: Any
) -> dict[str, Any]:
    """Write ``{"machine", "results", **meta}`` to ``path`` (if given) and return it."""
    for row in results:
        missing = {"name", "median_s", "p99_s", "n"} - row.keys()
        if missing:
            raise ValueError(f"benchmark row {row.get('name')!r} lacks {sorted(missing)}")
    report: dict[str, Any] = {"machine": machine_info(), "results": results, **meta}
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(report, indent=2) + "\n")
    return report


def print_table(results: list[dict[str, Any]]) -> None:
    """Print result rows as a small aligned table (µs)."""
    width = max(len(r["name"]) for r in results)
    print(f"{'name':<{width}}  {'median':>12}  {'p99':>12}  {'n':>6}")
    for r in results:
        print(
            f"{r['name']:<{width}}  {r['median_s'] * 1e6:10.1f}µs  {r['p99_s'] * 1e6:10.1f}µs  {r['n']:>6}"
        )
