"""How every hrc node process spins: one executor (events executor if this rclpy has it).

``HRC_EXECUTOR`` picks it: ``events`` (default; ``rclpy.experimental.EventsExecutor``, C++
event queue) or ``single`` (``SingleThreadedExecutor``). Never a multi-threaded one: two cores
are shared by the whole graph and the GIL serializes the callbacks anyway.
"""

from __future__ import annotations

import ctypes
import gc
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

__all__ = [
    "EXECUTORS",
    "freeze_heap",
    "init_ros",
    "keep_freed_memory",
    "make_executor",
    "raise_priority",
    "run_node",
    "spin_until_done",
]

_STOP = threading.Event()  # Ctrl-C while spinning: leave the spin loop between callbacks
_SPINNING = threading.Event()


def _on_sigint(signum: int, frame: object) -> None:
    if not _SPINNING.is_set():
        raise KeyboardInterrupt  # building / warming up: stop at once
    _STOP.set()


#: glibc mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3


def keep_freed_memory() -> bool:
    """Make glibc serve big blocks (< 32 MiB) from the heap and keep freed memory for reuse.

    Every 640×480 frame allocates and frees several 4.9 MB buffers (the middleware's copy, the
    message bytes, the decoded arrays). glibc hands blocks that big to ``mmap`` and returns them
    on ``free``, so each frame page-faulted ~1,200 fresh pages per buffer again: in `hrc bench
    graph` (grouped, 640×480) that made the replay + perception process take 76 % of a core
    and the frame's transport 10.4 ms median. Kept: 38 %, 2.3 ms; perception callback 13.0 →
    9.0 ms (the pipeline itself 8.3 → 7.1 ms; docs/benchmarks.md). The price is resident
    memory: up to 256 MiB freed at the heap's top may be kept instead of returned (measured
    over 60 s of that graph: 480 MB with it, 479 MB without). ``HRC_MALLOC=default`` leaves glibc's
    defaults. Called by :func:`init_ros`, before the middleware starts its threads.

    Returns:
        True when applied (glibc), False elsewhere or when turned off.
    """
    if os.environ.get("HRC_MALLOC", "") == "default":
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc (macOS, some musl builds)
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    ok = mallopt(_M_MMAP_THRESHOLD, 32 << 20) == 1
    ok = mallopt(_M_TRIM_THRESHOLD, 256 << 20) == 1 and ok
    return mallopt(_M_TOP_PAD, 64 << 20) == 1 and ok


def init_ros(args: list[str] | None = None) -> None:
    """``rclpy.init`` with hrc's Ctrl-C: a stop request, not an exception inside a callback.

    rclpy's own SIGINT/SIGTERM handler lets Python raise KeyboardInterrupt wherever the main
    thread is, mostly inside a subscription callback, which the executor logs as FATAL with a
    traceback on every clean shutdown (seen in every demo). Here SIGINT or SIGTERM sets a flag
    the spin loop reads between callbacks (within ``poll_s``); before spinning it still
    interrupts at once. Big buffers are kept for reuse first (:func:`keep_freed_memory`).
    """
    keep_freed_memory()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _on_sigint)
        signal.signal(signal.SIGTERM, _on_sigint)  # as rclpy's: systemd / launch stop the same way


EXECUTORS = ("events", "single")


def make_executor(kind: str | None = None, context: Context | None = None) -> Executor:
    """The executor ``kind`` (default: ``$HRC_EXECUTOR`` or ``events``)."""
    kind = kind or os.environ.get("HRC_EXECUTOR", "events")
    if kind not in EXECUTORS:
        raise ValueError(f"HRC_EXECUTOR must be one of {EXECUTORS}, got {kind!r}")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # older rclpy
            return SingleThreadedExecutor(context=context)
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def freeze_heap() -> None:
    """Collect once, then move every object alive now out of the collector's reach.

    A node process holds ~80k long-lived objects after start-up (rclpy, numpy, numba, the
    models); a full collection walks them all, 30–40 ms on this 2-core machine, inside whatever
    callback allocated last — a late command. After ``gc.freeze`` the collector only looks at
    objects made since (``gc.collect`` of the control process's heap: 31 ms → < 0.1 ms).
    """
    gc.collect()
    gc.freeze()


def raise_priority(prio: int | None = None, tids: Sequence[int] | None = None) -> int:
    """Put every thread of this process (or ``tids``) under SCHED_FIFO at ``prio`` (> 0).

    ``prio`` None: ``$HRC_RT_PRIORITY``.

    Called once the nodes are built and warmed up, right before spinning: loading kernels and
    models at FIFO held a core for seconds (the kernel's RT throttling fired) and starved a
    graph started beside it. All threads, so the middleware's receive threads keep up too.

    Returns:
        the priority applied (0: none; a refusal is printed, the node runs on unchanged).
    """
    if prio is None:
        try:
            prio = int(os.environ.get("HRC_RT_PRIORITY", "0"))
        except ValueError:
            prio = 0
    if prio <= 0:
        return 0
    done: list[int] = []
    try:
        for tid in tids if tids is not None else [int(t) for t in os.listdir("/proc/self/task")]:
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(prio))
            done.append(int(tid))
    except (OSError, AttributeError) as exc:
        for tid in done:  # all or none: a half-FIFO process would starve its own threads
            try:
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
            except OSError:
                pass
        print(f"hrc: SCHED_FIFO {prio} refused ({exc}): normal priority", file=sys.stderr)
        return 0
    return prio


def spin_until_done(
    nodes: Sequence[Node], executor: Executor, *, until: Sequence[Node] = (), poll_s: float = 0.1
) -> None:
    """Spin ``nodes`` until the context shuts down or a node of ``until`` sets ``done``.

    The nodes are built (and warmed up) by now: their heap is frozen first (:func:`freeze_heap`).
    """
    for n in nodes:
        executor.add_node(n)
    freeze_heap()
    raise_priority()
    context = nodes[0].context
    _SPINNING.set()
    try:
        while (context.ok() and not _STOP.is_set()
               and not any(getattr(n, "done", False) for n in until)):  # fmt: skip
            try:
                executor.spin_once(timeout_sec=poll_s)
            except Exception:
                if context.ok():
                    raise
                return  # the context was shut down under a running callback: not a failure
    finally:
        _SPINNING.clear()


def run_node(
    factory: Callable[[], Node],
    args: list[str] | None,
    *,
    fatal: tuple[type[BaseException], ...] = (),
    fatal_code: int = 2,
) -> int:
    """The console-script body of a node (Jazzy pattern: init, spin, destroy, try_shutdown).

    Spins until Ctrl-C, an external shutdown, or the node sets ``done``; a node with a
    ``close()`` method (the recorder) is closed before it is destroyed.

    Returns:
        0, or ``fatal_code`` when building the node raised one of ``fatal`` (printed), or 1
        when the node stopped itself with a ``failed`` reason (printed).
    """
    init_ros(args)
    node = executor = None
    try:
        node = factory()
        executor = make_executor()
        spin_until_done([node], executor, until=[node])
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except fatal as exc:
        print(f"{node.get_name() if node else factory.__name__}: {exc}", file=sys.stderr)
        return fatal_code
    else:
        if getattr(node, "failed", None):  # the node stopped itself on an error
            print(f"{node.get_name()}: {node.failed}", file=sys.stderr)
            return 1
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            if hasattr(node, "close"):
                node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
