"""Compile a CasADi function to C once and cache the shared library (never on the control path).

The cache key is a SHA-256 of the function's serialized graph, the CasADi version and the
compiler flags, so a changed robot, horizon or weight gets its own library. ``-O1``: in the
lab prototype -O3 compiled slower and ran no faster. Without a C compiler (or if compiling
fails) the CasADi virtual machine is used instead, with the same results.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from hrc_avoidance.nmpc.params import NmpcParams

__all__ = ["cache_directory", "compiled_function"]

_LOG = logging.getLogger(__name__)
CFLAGS = ("-O1", "-fPIC", "-shared")


def cache_directory(params: NmpcParams | None = None) -> Path:
    """Where compiled NMPC code lives: params.cache_dir, ``$HRC_CACHE_DIR/nmpc`` or ~/.cache."""
    if params is not None and params.cache_dir:
        return Path(params.cache_dir)
    env = os.environ.get("HRC_CACHE_DIR")
    if env:
        return Path(env) / "nmpc"
    return Path.home() / ".cache" / "hrc" / "nmpc"


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def compiled_function(fn: ca.Function, params: NmpcParams) -> ca.Function:
    """``fn`` as a compiled external function, building and caching it if needed.

    Returns ``fn`` itself (CasADi VM) when no compiler is available or compilation fails.
    """
    cc = _compiler()
    if cc is None:
        _LOG.warning("no C compiler found; NMPC uses the CasADi VM (slower)")
        return fn
    key = hashlib.sha256(
        (fn.serialize() + ca.__version__ + " ".join(CFLAGS)).encode()
    ).hexdigest()[:20]
    directory = cache_directory(params)
    lib = directory / f"{fn.name()}_{key}.so"
    if not lib.exists():
        try:
            _build(fn, cc, directory, lib)
        except (OSError, subprocess.CalledProcessError) as exc:
            _LOG.warning("NMPC code generation failed (%s); using the CasADi VM", exc)
            return fn
    return ca.external(fn.name(), str(lib))


def _build(fn: ca.Function, cc: str, directory: Path, lib: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        src = f"{fn.name()}.c"
        gen = ca.CodeGenerator(src, {"with_header": False})
        gen.add(fn)
        gen.generate(tmp + os.sep)
        out = Path(tmp) / lib.name
        _LOG.info("compiling %s (one-off, cached at %s)", fn.name(), lib)
        subprocess.run(
            [cc, *CFLAGS, str(Path(tmp) / src), "-o", str(out), "-lm"],
            check=True,
            capture_output=True,
        )
        os.replace(out, lib)  # atomic: concurrent builders never see a half-written library
