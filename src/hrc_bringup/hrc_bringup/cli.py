"""The ``hrc`` command: one door for users.

Each subcommand lives in its own module under :mod:`hrc_bringup.commands` and exposes
``register(subparsers) -> None``; the module adds its parser(s) and sets ``func`` on them
(``func(args) -> int``). Subcommand modules parse arguments and call into the packages;
they hold no algorithm of their own.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from hrc_bringup import commands


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every subcommand module registered."""
    parser = argparse.ArgumentParser(
        prog="hrc", description="Human-robot collision avoidance (ROS 2 Jazzy, Python)."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    groups: dict[str, argparse._SubParsersAction] = {}
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is None:
            continue
        group = getattr(module, "GROUP", None)
        if group is None:
            register(sub)
            continue
        if group not in groups:
            gp = sub.add_parser(group, help=commands.GROUP_HELP.get(group, group))
            gsub = gp.add_subparsers(dest=f"{group}_command", metavar="SUBCOMMAND")
            gsub.required = True
            groups[group] = gsub
        register(groups[group])
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hrc`` console script."""
    parser = build_parser()
    args = parser.parse_args(list(argv) if argv is not None else None)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
