"""A cached kernel that calls another module's kernel recompiles when that module changes
(numba itself checks only the kernel's own file: hrc_kinematics._numba_cache)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

KERNEL_A = "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + {}\n"
KERNEL_B = """from numba import njit

from hrc_kinematics._numba_cache import flush_stale_caches
from stalepkg.a import f


@njit(cache=True)
def g(x):
    return f(x) * 2.0


flush_stale_caches(__name__)
"""


def _run(root: Path) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), *sys.path])}
    env.pop("NUMBA_CACHE_DIR", None)
    code = "from stalepkg.b import g; print(g(1.0))"
    out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                         text=True, check=True, timeout=120)  # fmt: skip
    return out.stdout.strip()


def test_a_kernel_sees_the_change_of_a_kernel_it_calls_in_another_module(tmp_path: Path) -> None:
    pkg = tmp_path / "stalepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    a = pkg / "a.py"
    a.write_text(KERNEL_A.format("1.0"))
    (pkg / "b.py").write_text(KERNEL_B)
    assert _run(tmp_path) == "4.0"
    assert _run(tmp_path) == "4.0"  # from the cache
    assert list((pkg / "__pycache__").glob("b.g-*.nbc")), "b.g was not cached"
    st = a.stat()
    a.write_text(KERNEL_A.format("2.0"))  # same size: only the time stamp tells
    os.utime(a, ns=(st.st_atime_ns, st.st_mtime_ns + 2_000_000_000))
    assert _run(tmp_path) == "6.0"
