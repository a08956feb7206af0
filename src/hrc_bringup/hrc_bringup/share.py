"""Where the installed data of an hrc package is: ``share/<pkg>`` of its install prefix.

colcon and a (non-editable) pip install put ``data_files`` under ``<prefix>/share/<pkg>``
(found through the ament index, or ``sys.prefix`` for a venv); an editable install of a
checkout does not install them, so the checkout's own folders are the fallback there.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import hrc_bringup

__all__ = ["data_path", "share_dirs"]

# src/hrc_bringup/hrc_bringup/__init__.py → the repository root (an editable checkout only).
_CHECKOUT = Path(hrc_bringup.__file__).resolve().parents[3]


def share_dirs(package: str) -> list[Path]:
    """Candidate ``share/<package>`` folders, in lookup order (existing ones only)."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    out: list[Path] = []
    for pre in prefixes:
        d = Path(pre) / "share" / package
        if d.is_dir() and d not in out:
            out.append(d)
    return out


def data_path(package: str, rel: str, *, checkout: str | None = None) -> Path:
    """``share/<package>/<rel>`` of an install, else ``<repo>/<checkout>`` of a checkout.

    Returns the first that exists, or the install location it should be at (so an error
    message names where it was looked for).
    """
    for d in share_dirs(package):
        if (d / rel).exists():
            return d / rel
    if checkout is not None and (_CHECKOUT / checkout).exists():
        return _CHECKOUT / checkout
    return Path(sys.prefix) / "share" / package / rel
