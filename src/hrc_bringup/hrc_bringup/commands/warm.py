"""``hrc warm``: compile the nodes' numba kernels into the on-disk cache once after an install.

``make setup`` runs it; after ``pip install`` or ``colcon build`` run it once yourself. Without
it the first start of each node compiles before it subscribes (perception ~8 s, avoidance
~15 s here): safe (the node is not ready, nothing is commanded) but late.
"""

from __future__ import annotations

import argparse


def _run(args: argparse.Namespace) -> int:
    from hrc_bringup.warm_kernels import main

    return main()


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hrc warm``."""
    p = sub.add_parser(
        "warm", help="compile the nodes' numba kernels into the cache (once per install)"
    )
    p.set_defaults(func=_run)
