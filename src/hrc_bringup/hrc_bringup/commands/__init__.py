"""Subcommands of ``hrc``: one module each, with ``register(subparsers)``.

A module that sets ``GROUP = "bench"`` (or "robot", "scenario", ...) is registered under
``hrc GROUP ...``; without ``GROUP`` it is a top-level command.
"""

GROUP_HELP = {
    "bags": "the shipped ROS 2 bags",
    "bench": "benchmarks that write JSON ({machine, results: [{name, median_s, p99_s, n}]})",
    "robot": "robot models",
    "scenario": "offline scenarios: controller + delayed arm + obstacles",
}
