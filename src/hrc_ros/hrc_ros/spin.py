"""How every hrc node process spins: one executor (events executor if this rclpy has it).

``HRC_EXECUTOR`` picks it: ``events`` (default; ``rclpy.experimental.EventsExecutor``, C++
event queue) or ``single`` (``SingleThreadedExecutor``). Never a multi-threaded one: two cores
are shared by the whole graph and the GIL serializes the callbacks anyway.
"""

from __future__ import annotations

import gc
import os
import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

__all__ = ["EXECUTORS", "freeze_heap", "make_executor", "run_node", "spin_until_done"]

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


def spin_until_done(
    nodes: Sequence[Node], executor: Executor, *, until: Sequence[Node] = (), poll_s: float = 0.1
) -> None:
    """Spin ``nodes`` until the context shuts down or a node of ``until`` sets ``done``.

    The nodes are built (and warmed up) by now: their heap is frozen first (:func:`freeze_heap`).
    """
    for n in nodes:
        executor.add_node(n)
    freeze_heap()
    context = nodes[0].context
    while context.ok() and not any(getattr(n, "done", False) for n in until):
        try:
            executor.spin_once(timeout_sec=poll_s)
        except Exception:
            if context.ok():
                raise
            return  # Ctrl-C shut the context down under a running callback: not a failure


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
    rclpy.init(args=args)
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
