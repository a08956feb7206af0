"""Every error of the project survives pickling: `hrc bench crossings` and the robustness sweep
run scenarios in worker processes, and an error raised there comes back pickled (an error
whose ``__init__`` takes more than the message used to crash the pool instead)."""

from __future__ import annotations

import importlib
import inspect
import pickle

import pytest

MODULES = (
    "hrc_kinematics.errors",
    "hrc_perception.errors",
    "hrc_avoidance.errors",
    "hrc_avoidance.nmpc.errors",
    "hrc_avoidance.ros.errors",
    "hrc_sim.errors",
    "hrc_sim.camera.errors",
    "hrc_sim.ros.errors",
    "hrc_sim.robustness",
    "hrc_ros.errors",
    "hrc_bringup.launcher",
)

#: Sample constructor arguments by parameter name.
SAMPLE = {
    "source": "a.yaml", "field": "task.duration_s", "reason": "must be > 0", "name": "gain",
    "value": -1.0, "known": ["clikfr", "nmpc"], "path": "a.pcd", "element": "person",
    "node": "avoidance", "problems": ["rate_hz: must be > 0"], "target": (1.0, 2.0, 3.0),
    "distance_m": 1.2, "reach_m": 0.6,
}  # fmt: skip


def _errors() -> list[type[BaseException]]:
    out = []
    for name in MODULES:
        mod = importlib.import_module(name)
        for obj in vars(mod).values():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__ == name:
                out.append(obj)
    return out


@pytest.mark.parametrize("cls", _errors(), ids=lambda c: f"{c.__module__}.{c.__name__}")
def test_errors_survive_pickling(cls: type[BaseException]) -> None:
    params = [p for p in inspect.signature(cls.__init__).parameters.values() if p.name != "self"]
    if params and params[0].kind is inspect.Parameter.VAR_POSITIONAL:
        args: list[object] = ["something is wrong"]
    else:
        args = [SAMPLE.get(p.name, "something is wrong") for p in params]
    exc = cls(*args)
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is cls
    assert str(back) == str(exc)
    assert {k: v for k, v in vars(back).items()} == {k: v for k, v in vars(exc).items()}
