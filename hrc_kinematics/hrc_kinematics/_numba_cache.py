"""Numba's on-disk cache across modules: stale kernels are flushed.

Numba (0.68) invalidates a ``cache=True`` kernel only when *its own* source file changes
(numba/numba#8396 is unmerged): a kernel compiled with another module's kernel inlined keeps
the old code after that module is edited. In a working tree this ran the guard's rollouts
with the old reference sampling after ``clikfr/_step_kernel.py`` changed (margins off by
mm, silently). Each module with cached kernels ends with ``flush_stale_caches(__name__)``:
it stamps the files of every module whose kernels it references (transitively) and, when the
stamp differs from the one stored beside the cache, flushes its own kernels' cache indexes
(they recompile on first call, once).
"""

from __future__ import annotations

import hashlib
import os
import sys
from types import ModuleType
from typing import Any

from numba.core.caching import FunctionCache
from numba.core.registry import CPUDispatcher

__all__ = ["flush_stale_caches"]


def _kernels(mod: ModuleType) -> list[Any]:
    return [v for v in vars(mod).values() if isinstance(v, CPUDispatcher)]


def _dependencies(name: str, seen: set[str]) -> set[str]:
    """Modules whose kernels ``name`` references, and theirs (transitively)."""
    mod = sys.modules.get(name)
    if mod is None:
        return seen
    for k in _kernels(mod):
        m = k.py_func.__module__
        if m != name and m not in seen:
            seen.add(m)
            _dependencies(m, seen)
    return seen


def _stamp(modules: list[str]) -> str:
    h = hashlib.sha256()
    for m in modules:
        f = getattr(sys.modules.get(m), "__file__", None) or ""
        try:
            st = os.stat(f)
            h.update(f"{m} {st.st_mtime_ns} {st.st_size}\n".encode())
        except OSError:
            h.update(f"{m} ?\n".encode())
    return h.hexdigest()


def flush_stale_caches(name: str) -> bool:
    """Flush the cached kernels of module ``name`` if a module they call has changed.

    Returns True when it flushed. No-op for a module without cached kernels or without
    kernels from other modules.
    """
    mod = sys.modules[name]
    own = [
        k
        for k in _kernels(mod)
        if k.py_func.__module__ == name and isinstance(getattr(k, "_cache", None), FunctionCache)
    ]
    deps = sorted(_dependencies(name, set()) - {name})
    if not own or not deps:
        return False
    stamp = _stamp(deps)
    path = os.path.join(own[0]._cache._cache_path, f"{name}.deps")
    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == stamp:
                return False
    except OSError:
        pass
    for k in own:
        k._cache.flush()
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(stamp)
    except OSError:
        pass  # an unwritable cache directory: numba cannot cache there either
    return True
