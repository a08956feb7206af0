"""Run several hrc nodes in one process on one executor (``hrc launch --mode single``).

``python -m hrc_bringup.single_process GRAPH.json`` where the JSON is a list of node specs
``{name, module, params_file, remap, on_exit}`` written by :mod:`hrc_bringup.launcher`. Each
module's node class (the one ``rclpy.node.Node`` subclass it defines) is built with the same
``--ros-args`` a separate process would get (params file, remaps), so both launch modes
configure nodes identically. All nodes share one context (one DDS participant) and one
executor (:func:`hrc_ros.spin.make_executor`, the events executor by default).

Exit code: 0 when a node with ``on_exit: shutdown`` sets ``done`` or on Ctrl-C; 2 when a node
cannot be built; 1 when a callback raises or a node stopped itself with a ``failed`` reason.
"""

from __future__ import annotations

import importlib
import json
import sys
import traceback
from pathlib import Path
from typing import Any

__all__ = ["main", "node_class"]


def node_class(module: str) -> type:
    """The one ``rclpy.node.Node`` subclass defined in ``module``."""
    from rclpy.node import Node

    mod = importlib.import_module(module)
    found = [v for v in vars(mod).values()
             if isinstance(v, type) and issubclass(v, Node) and v.__module__ == mod.__name__]  # fmt: skip
    if len(found) != 1:
        raise ValueError(f"{module} defines {len(found)} Node classes, need exactly one")
    return found[0]


def main(argv: list[str] | None = None) -> int:
    """Build every node of the graph file and spin them on one executor."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m hrc_bringup.single_process GRAPH.json", file=sys.stderr)
        return 2
    import rclpy
    from hrc_ros.spin import init_ros, make_executor, spin_until_done
    from rclpy.executors import ExternalShutdownException

    specs: list[dict[str, Any]] = json.loads(Path(argv[0]).read_text())
    init_ros()
    nodes, until, code, executor = [], [], 0, None
    try:
        for s in specs:
            ros_args = ["--ros-args"]
            if s.get("params_file"):
                ros_args += ["--params-file", s["params_file"]]
            for a, b in s.get("remap", {}).items():
                ros_args += ["-r", f"{a}:={b}"]
            try:
                node = node_class(s["module"])(cli_args=ros_args)
            except Exception as exc:  # a bad parameter or module: report which node
                print(f"{s['name']}: {exc}", file=sys.stderr)
                return 2
            nodes.append(node)
            if s.get("on_exit", "shutdown") == "shutdown":
                until.append(node)
        executor = make_executor()
        print(f"[single] {len(nodes)} nodes on {type(executor).__name__}", file=sys.stderr)
        spin_until_done(nodes, executor, until=until)
        for n in nodes:
            if getattr(n, "failed", None):  # a node stopped itself on an error
                print(f"{n.get_name()}: {n.failed}", file=sys.stderr)
                code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        traceback.print_exc()
        code = 1
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        for n in nodes:
            if hasattr(n, "close"):
                n.close()
            n.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
