"""Scenario files: robot, task, delay, limits, obstacles, controller parameters, thesis numbers.

A scenario is a YAML file (the shipped ones live next to this module; ``load_scenario``
also takes a path). Lengths are SI (``*_m``, ``*_m_s``) or, where a number is copied from
the thesis, millimetres with an explicit ``*_mm`` / ``*_mm_s`` key; angles are ``*_rad`` or
``*_deg``. The loader converts everything to SI once, here at the edge. Schema::

    name: str                      # defaults to the file stem
    description: str
    notes: str                     # deviations from the thesis and why
    robot: elfin5 | elfin5_thesis | planar3 | PATH
    period_s: 0.0333               # control period T_s
    delay_samples: 0               # τ_d (3.20)
    task:
      start: {position_mm|position_m: [x, y, z], rpy_deg|rpy_rad: [r, p, y]}  # or q_deg|q_rad
      goal:  {position_mm|position_m: [...], rpy_deg|rpy_rad: [...]}
      duration_s: 3.33             # LSPB reference duration
      ik_seed_deg|ik_seed_rad: [...]   # branch for the start pose (optional)
    goal_tolerance: {position_m: 1.0e-4, orientation_rad: 0.1}
    max_time_s: 30.0               # "not reached" after this
    smoke_time_s: 4.0              # run length in the test suite's smoke run
    limits: {lower_deg, upper_deg, velocity_deg_s, acceleration_deg_s2}  # optional, scalars broadcast
    speed_mm_s: 60                 # speed of spheres given with a ``direction``
    obstacles:
      spheres: [{name, center_mm|center_m, radius_mm|radius_m,
                 velocity_mm_s|velocity_m_s | direction}]
      planes:  [{name, normal, point_mm|point_m}]       # normal toward the robot
    controller: {clikfr: {...}, none: {...}}             # parameters per controller name
    sweep: {speed_mm_s: [...], delay_samples: [...]}     # rows of ``hrc bench thesis``
    reference: [{speed_mm_s?, delay_samples?, normalized_time, compute_time_s,
                 min_distance_mm, position_error_mm, orientation_error_deg, source}]
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hrc_kinematics.obstacles import HumanModel, Plane, Seeding
from numpy.typing import NDArray

from hrc_sim.errors import InvalidScenario

__all__ = [
    "PlaneSpec",
    "Scenario",
    "SphereSpec",
    "list_scenarios",
    "load_scenario",
    "rpy_matrix",
    "scenario_from_mapping",
]

FloatArray = NDArray[np.float64]
_PACKAGE = "hrc_sim.scenarios"
# Longest run a scenario may ask for (s): the runner allocates its arrays up front, so 1e12 s
# was a 218 TiB MemoryError; one hour of 30 Hz steps is 108 000 rows.
MAX_TIME_S = 3600.0


def rpy_matrix(rpy: Sequence[float]) -> FloatArray:
    """Rotation from roll-pitch-yaw about fixed x, y, z: ``Rz(y)·Ry(p)·Rx(r)`` (rad)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class SphereSpec:
    """A sphere obstacle: centre at t = 0 (m), radius (m), velocity (m/s) or unit direction."""

    name: str
    center: FloatArray
    radius: float
    velocity: FloatArray
    direction: FloatArray | None = None  # when set, velocity = direction · speed


@dataclass(frozen=True)
class PlaneSpec:
    """A static plane obstacle (normal toward the robot)."""

    name: str
    plane: Plane


@dataclass(frozen=True)
class Scenario:
    """One loaded, validated scenario (SI units). See the module docstring for the file."""

    name: str
    source: str
    robot: str
    period_s: float
    delay_samples: int
    start_pose: FloatArray | None
    start_q: FloatArray | None
    goal_pose: FloatArray
    duration_s: float
    ik_seed: FloatArray | None
    tolerance_position_m: float
    tolerance_orientation_rad: float
    max_time_s: float
    smoke_time_s: float
    speed_mm_s: float | None
    spheres: tuple[SphereSpec, ...]
    planes: tuple[PlaneSpec, ...]
    limits: Mapping[str, FloatArray | float]
    controllers: Mapping[str, Mapping[str, Any]]
    sweep: Mapping[str, tuple[Any, ...]]
    reference: tuple[Mapping[str, Any], ...]
    description: str = ""
    notes: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    def with_overrides(
        self,
        *,
        speed_mm_s: float | None = None,
        delay_samples: int | None = None,
        max_time_s: float | None = None,
    ) -> Scenario:
        """Copy with another obstacle speed, delay or time-out."""
        changes: dict[str, Any] = {}
        if speed_mm_s is not None:
            if not (math.isfinite(speed_mm_s) and speed_mm_s >= 0):
                raise InvalidScenario(self.source, "speed_mm_s", f"must be ≥ 0, got {speed_mm_s}")
            changes["speed_mm_s"] = float(speed_mm_s)
        if delay_samples is not None:
            if int(delay_samples) != delay_samples or delay_samples < 0:
                raise InvalidScenario(
                    self.source,
                    "delay_samples",
                    f"must be a whole number ≥ 0, got {delay_samples}",
                )
            changes["delay_samples"] = int(delay_samples)
        if max_time_s is not None:
            if not (math.isfinite(max_time_s) and self.period_s <= max_time_s <= MAX_TIME_S):
                raise InvalidScenario(self.source, "max_time_s",
                                      f"must be in [{self.period_s:g}, {MAX_TIME_S:g}] s, "
                                      f"got {max_time_s}")  # fmt: skip
            changes["max_time_s"] = float(max_time_s)
        return dataclasses.replace(self, **changes)

    def sphere_velocities(self) -> FloatArray:
        """(k, 3) sphere velocities (m/s), with ``direction`` spheres at ``speed_mm_s``."""
        v = np.zeros((len(self.spheres), 3))
        for i, s in enumerate(self.spheres):
            if s.direction is not None:
                v[i] = s.direction * (self.speed_mm_s or 0.0) * 1e-3
            else:
                v[i] = s.velocity
        return v

    def obstacles_at(self, t: float) -> HumanModel:
        """Ground-truth obstacles at time ``t`` (s): spheres moved at constant velocity."""
        k = len(self.spheres)
        v = self.sphere_velocities()
        c0 = np.array([s.center for s in self.spheres]).reshape(k, 3)
        r = np.array([s.radius for s in self.spheres]).reshape(k)
        return HumanModel(
            centers=c0 + v * t,
            radii=r,
            velocities=v,
            planes=tuple(p.plane for p in self.planes),
            stamp=t,
            frame="base",
            seeding=Seeding.GROUND_TRUTH,
        )

    def reference_for(self, speed_mm_s: float | None, delay_samples: int) -> dict[str, Any]:
        """The thesis's numbers for this row (``{}`` when the thesis has none)."""
        for row in self.reference:
            if "speed_mm_s" in row and (
                speed_mm_s is None or abs(row["speed_mm_s"] - speed_mm_s) > 1e-9
            ):
                continue
            if "delay_samples" in row and row["delay_samples"] != delay_samples:
                continue
            return dict(row)
        return {}


# Loading.


def list_scenarios() -> list[str]:
    """Names of the scenario files shipped with hrc_sim."""
    root = importlib.resources.files(_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or any scenario file by path."""
    text: str
    source = str(name_or_path)
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        try:
            text = path.read_text()
        except OSError as exc:
            raise InvalidScenario(source, "", f"cannot read: {exc.strerror}") from None
    else:
        res = importlib.resources.files(_PACKAGE) / f"{name_or_path}.yaml"
        if not res.is_file():
            raise InvalidScenario(
                source, "", f"no such scenario; shipped: {', '.join(list_scenarios())}"
            )
        text = res.read_text()
        source = f"{name_or_path}.yaml"
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InvalidScenario(source, "", f"not valid YAML: {exc}") from None
    if not isinstance(raw, Mapping):
        raise InvalidScenario(source, "", "the file must hold a mapping")
    raw = dict(raw)
    raw.setdefault("name", Path(source).stem)
    return scenario_from_mapping(raw, source)


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, reason: str) -> InvalidScenario:
        return InvalidScenario(self.source, where, reason)

    def number(self, v: Any, where: str, *, lo: float = -math.inf, hi: float = math.inf) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(where, f"must be a finite number, got {v!r}")
        if not lo <= v <= hi:
            raise self.fail(where, f"must be in [{lo}, {hi}], got {v}")
        return float(v)

    def vector(self, v: Any, where: str, size: int | None = None) -> FloatArray:
        if not isinstance(v, Sequence) or isinstance(v, str):
            raise self.fail(where, f"must be a list of numbers, got {v!r}")
        out = np.array([self.number(x, f"{where}[{i}]") for i, x in enumerate(v)])
        if size is not None and out.size != size:
            raise self.fail(where, f"must have {size} numbers, got {out.size}")
        return out

    def scaled(
        self,
        d: Mapping[str, Any],
        base: str,
        where: str,
        size: int | None,
        *,
        units: Mapping[str, float],
        required: bool = True,
    ) -> Any:
        """Read ``base_<unit>`` from ``d`` in exactly one unit and convert to SI."""
        found = [(u, f) for u, f in units.items() if f"{base}_{u}" in d]
        if len(found) > 1:
            raise self.fail(
                f"{where}.{base}", f"give one of {[f'{base}_{u}' for u in units]}, not several"
            )
        if not found:
            if required:
                raise self.fail(f"{where}.{base}_{next(iter(units))}", "is missing")
            return None
        unit, factor = found[0]
        key = f"{where}.{base}_{unit}"
        val = d[f"{base}_{unit}"]
        if size is None:
            return self.number(val, key) * factor
        return self.vector(val, key, size if size > 0 else None) * factor


_LEN = {"m": 1.0, "mm": 1e-3}
_ANG = {"rad": 1.0, "deg": math.pi / 180.0}
_SPEED = {"m_s": 1.0, "mm_s": 1e-3}


def _mapping(rd: _Reader, v: Any, where: str) -> Mapping[str, Any]:
    if v is None:
        return {}
    if not isinstance(v, Mapping):
        raise rd.fail(where, f"must be a mapping, got {type(v).__name__}")
    return v


def _pose(rd: _Reader, d: Mapping[str, Any], where: str) -> FloatArray:
    T = np.eye(4)
    T[:3, 3] = rd.scaled(d, "position", where, 3, units=_LEN)
    T[:3, :3] = rpy_matrix(rd.scaled(d, "rpy", where, 3, units=_ANG))
    return T


def scenario_from_mapping(raw: Mapping[str, Any], source: str = "<mapping>") -> Scenario:
    """Validate a parsed scenario mapping and convert it to SI units."""
    rd = _Reader(source)
    known = {
        "name",
        "description",
        "notes",
        "robot",
        "period_s",
        "delay_samples",
        "task",
        "goal_tolerance",
        "max_time_s",
        "smoke_time_s",
        "limits",
        "speed_mm_s",
        "obstacles",
        "controller",
        "sweep",
        "reference",
        "extra",
    }
    unknown = set(raw) - known
    if unknown:
        raise rd.fail(sorted(unknown)[0], f"unknown field; known: {sorted(known)}")
    for key in ("name", "robot"):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise rd.fail(key, "must be a non-empty string")
    task = _mapping(rd, raw.get("task"), "task")
    if "start" not in task or "goal" not in task:
        raise rd.fail("task", "needs start and goal")
    start = _mapping(rd, task["start"], "task.start")
    start_q = rd.scaled(start, "q", "task.start", 0, units=_ANG, required=False)
    start_pose = None if start_q is not None else _pose(rd, start, "task.start")
    goal = _pose(rd, _mapping(rd, task["goal"], "task.goal"), "task.goal")
    duration = rd.number(task.get("duration_s"), "task.duration_s", lo=1e-3)
    seed = rd.scaled(task, "ik_seed", "task", 0, units=_ANG, required=False)
    period = rd.number(raw.get("period_s", 1.0 / 30.0), "period_s", lo=1e-4, hi=1.0)
    delay = raw.get("delay_samples", 0)
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise rd.fail("delay_samples", f"must be a whole number ≥ 0, got {delay!r}")
    tol = _mapping(rd, raw.get("goal_tolerance"), "goal_tolerance")
    tol_p = rd.number(tol.get("position_m", 1e-4), "goal_tolerance.position_m", lo=1e-9)
    tol_r = rd.number(tol.get("orientation_rad", 0.1), "goal_tolerance.orientation_rad", lo=1e-9)
    max_time = rd.number(
        raw.get("max_time_s", min(10 * duration, MAX_TIME_S)),
        "max_time_s",
        lo=period,
        hi=MAX_TIME_S,
    )
    smoke = rd.number(
        raw.get("smoke_time_s", min(max_time, 3.0)), "smoke_time_s", lo=period, hi=MAX_TIME_S
    )
    speed = raw.get("speed_mm_s")
    speed = None if speed is None else rd.number(speed, "speed_mm_s", lo=0.0)

    limits: dict[str, Any] = {}
    lim = _mapping(rd, raw.get("limits"), "limits")
    for base, units in (("lower", _ANG), ("upper", _ANG)):
        for u, f in units.items():
            if f"{base}_{u}" in lim:
                v = lim[f"{base}_{u}"]
                limits[base] = (
                    rd.vector(v, f"limits.{base}_{u}")
                    if isinstance(v, Sequence)
                    else rd.number(v, f"limits.{base}_{u}")
                ) * f
    for base, units in (
        ("velocity", {"rad_s": 1.0, "deg_s": math.pi / 180}),
        ("acceleration", {"rad_s2": 1.0, "deg_s2": math.pi / 180}),
    ):
        for u, f in units.items():
            if f"{base}_{u}" in lim:
                v = lim[f"{base}_{u}"]
                limits[base] = (
                    rd.vector(v, f"limits.{base}_{u}")
                    if isinstance(v, Sequence)
                    else rd.number(v, f"limits.{base}_{u}", lo=1e-9)
                ) * f
    extra_lim = (
        set(lim)
        - {f"{b}_{u}" for b in ("lower", "upper") for u in _ANG}
        - {"velocity_rad_s", "velocity_deg_s", "acceleration_rad_s2", "acceleration_deg_s2"}
    )
    if extra_lim:
        raise rd.fail(f"limits.{sorted(extra_lim)[0]}", "unknown limit field")

    obs = _mapping(rd, raw.get("obstacles"), "obstacles")
    spheres = []
    for i, s in enumerate(obs.get("spheres") or []):
        where = f"obstacles.spheres[{i}]"
        s = _mapping(rd, s, where)
        center = rd.scaled(s, "center", where, 3, units=_LEN)
        radius = rd.scaled(s, "radius", where, None, units=_LEN)
        if radius <= 0:
            raise rd.fail(f"{where}.radius", f"must be positive, got {radius}")
        vel = rd.scaled(s, "velocity", where, 3, units=_SPEED, required=False)
        direction = None
        if "direction" in s:
            if vel is not None:
                raise rd.fail(where, "give velocity or direction, not both")
            direction = rd.vector(s["direction"], f"{where}.direction", 3)
            norm = float(np.linalg.norm(direction))
            if norm < 1e-12:
                raise rd.fail(f"{where}.direction", "must be non-zero")
            direction = direction / norm
            if speed is None:
                raise rd.fail("speed_mm_s", f"is needed by {where}.direction")
        spheres.append(
            SphereSpec(
                str(s.get("name", f"sphere{i}")),
                center,
                radius,
                np.zeros(3) if vel is None else vel,
                direction,
            )
        )
    planes = []
    for i, p in enumerate(obs.get("planes") or []):
        where = f"obstacles.planes[{i}]"
        p = _mapping(rd, p, where)
        n = rd.vector(p.get("normal"), f"{where}.normal", 3)
        point = rd.scaled(p, "point", where, 3, units=_LEN)
        if np.linalg.norm(n) < 1e-12:
            raise rd.fail(f"{where}.normal", "must be non-zero")
        n = n / np.linalg.norm(n)
        planes.append(PlaneSpec(str(p.get("name", f"plane{i}")), Plane(n, -float(n @ point))))
    if set(obs) - {"spheres", "planes"}:
        raise rd.fail(
            f"obstacles.{sorted(set(obs) - {'spheres', 'planes'})[0]}",
            "unknown obstacle kind (spheres, planes)",
        )

    controllers = _mapping(rd, raw.get("controller"), "controller")
    for k, v in controllers.items():
        _mapping(rd, v, f"controller.{k}")
    sweep_raw = _mapping(rd, raw.get("sweep"), "sweep")
    sweep: dict[str, tuple[Any, ...]] = {}
    for k, v in sweep_raw.items():
        if k not in ("speed_mm_s", "delay_samples"):
            raise rd.fail(f"sweep.{k}", "can sweep speed_mm_s and delay_samples")
        vals = rd.vector(v, f"sweep.{k}")
        sweep[k] = (
            tuple(int(x) for x in vals) if k == "delay_samples" else tuple(float(x) for x in vals)
        )
    ref = raw.get("reference") or []
    if isinstance(ref, Mapping):
        ref = [ref]
    if not isinstance(ref, Sequence):
        raise rd.fail("reference", "must be a list of mappings")
    reference = tuple(dict(_mapping(rd, r, f"reference[{i}]")) for i, r in enumerate(ref))
    return Scenario(
        name=str(raw["name"]),
        source=source,
        robot=str(raw["robot"]),
        period_s=period,
        delay_samples=int(delay),
        start_pose=start_pose,
        start_q=start_q,
        goal_pose=goal,
        duration_s=duration,
        ik_seed=seed,
        tolerance_position_m=tol_p,
        tolerance_orientation_rad=tol_r,
        max_time_s=max_time,
        smoke_time_s=smoke,
        speed_mm_s=speed,
        spheres=tuple(spheres),
        planes=tuple(planes),
        limits=limits,
        controllers={k: dict(v or {}) for k, v in controllers.items()},
        sweep=sweep,
        reference=reference,
        description=str(raw.get("description", "")),
        notes=str(raw.get("notes", "")),
        extra=dict(_mapping(rd, raw.get("extra"), "extra")),
    )
