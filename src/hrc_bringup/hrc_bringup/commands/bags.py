"""``hrc bags make``: regenerate the shipped bags in bags/ (synthetic D415 person reaching)."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

GROUP = "bags"


def _make(args: argparse.Namespace) -> int:
    from hrc_sim.ros.make_bags import make_synthetic_bag

    out = Path(args.out) / "synthetic_reach"
    if out.exists():
        if not args.force:
            print(f"{out} exists (use --force to replace it)")
            return 1
        shutil.rmtree(out)
    counts = make_synthetic_bag(out, duration_s=args.duration)
    size = sum(f.stat().st_size for f in out.iterdir()) / 1e6
    print(f"wrote {out}: {counts}, {size:.1f} MB")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc bags make``."""
    p = sub.add_parser("make", help="regenerate bags/synthetic_reach (MCAP, zstd)")
    p.add_argument("--out", default="bags", help="output folder (default bags/)")
    p.add_argument("--duration", type=float, default=2.4, help="seconds at 30 Hz")
    p.add_argument("--force", action="store_true", help="replace existing bags")
    p.set_defaults(func=_make)
