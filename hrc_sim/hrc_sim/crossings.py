"""Random crossing scenarios: spheres on straight lines aimed at the arm's plain-tracking motion.

``generate(seed, count)`` returns ``count`` ordinary scenario mappings (the format of
:mod:`hrc_sim.scenarios`; ``write(...)`` saves them as YAML) for the real ``elfin5`` with
τ_d = 2 and T = 1/30 s. Scenario ``i`` of a seed is drawn from its own generator
``numpy.random.default_rng([seed, attempt])`` (``attempt`` counts rejected draws too and is
stored in ``extra``), so every file is reproducible on its own. Sampling rules, in order:

Task (start, goal, LSPB):
  * start joints uniform within the joint limits shrunk by 35° on each side (joint 5 uniform
    over the same range minus ±20° around its singular 0), then rejected unless the tool point is 0.05–0.75 m high,
    0.30–0.80 m from the base z axis, and the wrist centre ≥ 0.15 m high;
  * goal position = start position + L·u, L uniform in 0.30–0.80 m, u uniform on the unit
    sphere restricted to |u_z| ≤ 0.5; goal orientation = start orientation turned by a rotation vector
    of uniform direction and angle uniform in 0–45°;
  * the straight line (positions linear, orientation slerp, LSPB timing) is checked by IK at
    41 equally spaced times,
    each solved by Newton steps on the Jacobian from the previous solution (the branch plain
    tracking follows; converged to 1e-9 within 20 steps): every point must solve, consecutive solutions differ by ≤ 0.25 rad per joint, every joint stays ≥ 20°
    inside its limits, |sin q5| ≥ sin 15° (wrist), the 6×6 Jacobian's smallest singular
    value ≥ 0.04 (elbow/shoulder), the tool ≥ 0.03 m high and ≥ 0.25 m from the base axis;
  * duration uniform in 2–4 s (LSPB, blend T/3; drawn before the line check); the IK path's
    finite differences over those 41 times must need ≤ 70 % of the joint velocity and
    ≤ 70 % of the joint acceleration limits.

Spheres (1–3, count uniform):
  * size class hand (radius 40–60 mm, p 0.45), forearm (50–70 mm, p 0.35) or head
    (90–120 mm, p 0.20), radius uniform within the class;
  * target: the tool point, the wrist centre or a point uniform along the forearm capsule
    (p 1/3 each), taken on the plain-tracking (``none``) run at a time t_hit uniform in
    0.2–0.9 of the duration;
  * speed uniform in 0.2–1.6 m/s, constant; direction from one of three families:
    any side (p 0.5: uniform on the sphere with |d_z| ≤ 0.8), from behind (p 0.25: within
    35° of the target point's own velocity, i.e. overtaking along the motion), from the
    torso side (p 0.25: within 35° of the horizontal direction from outside toward the base
    axis through the target);
  * the line passes the target at t_hit with a miss distance uniform in
    0–0.6·(r_sphere + r_capsule) in a uniform direction perpendicular to it.

Torso plane (p 1/3): vertical, normal toward the base, azimuth = the azimuth of the mean tool
position of the nominal motion ± 45° (uniform); placed so that the nominal motion's closest
capsule is 0.06–0.25 m (uniform) in front of it; redrawn (up to 10 times, else no plane)
when the base axis would be < 0.25 m in front of it.

Kept only if (a) plain tracking penetrates: the ``none`` run's between-samples separation
against the true obstacles is < 0, (b) at t = 0 every obstacle is ≥ 50 mm clear of the arm,
(c) every sphere is ≥ 50 mm clear of the arm for the first 0.3 s of the nominal motion (no
contact before a controller could possibly act), (d) every sphere stays ≥ 50 mm clear of the
capsules no joint moves (elfin5's link 1 on the joint-1 axis: ``robot.moving_capsules``
leaves it out) until the time-out, checked every 10 ms: a sphere running into the column over
the base cannot be dodged by any joint (that is the safety shield's case, not avoidance), (e) no sphere passes through the table top the robot
stands on (the slab of :class:`hrc_sim.camera.Scene`: x −0.40…0.72 m, |y| ≤ 0.80 m, z −0.04…0 m)
until the time-out, checked every 5 ms: a hand cannot rise through a table, and in the
perceived cell (``hrc bench crossings --perception``) such a part is hidden under it until it
emerges beside the arm (crossing_s1_006 of the first family did). Goal tolerance 1 mm / 0.1 rad, time-out
duration + 10 s. ``extra`` records the draw (seed, attempt, targets, t_hit, kinds, speeds,
families, plane) for the bench's splits.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hrc_kinematics.ik import continue_ik
from hrc_kinematics.trajectory import LinePoseReference
from hrc_kinematics.transforms import so3_exp
from numpy.typing import NDArray

from hrc_kinematics import load_robot

__all__ = [
    "FAMILY",
    "CrossingConfig",
    "generate",
    "table_slab",
    "through_table",
    "write",
]

FloatArray = NDArray[np.float64]

ROBOT = "elfin5"
PERIOD_S = 1.0 / 30.0
DELAY_SAMPLES = 2
#: The rule set's version, in every file's ``extra.family`` (1: before rule (e); the figures
#: in docs/benchmarks.md before 2026-12-17 10:00 UTC; ``CrossingConfig(avoid_table=False)``).
FAMILY = 2
_DEG = math.pi / 180.0

#: size class -> (probability, radius range m)
SPHERE_KINDS: dict[str, tuple[float, tuple[float, float]]] = {
    "hand": (0.45, (0.040, 0.060)),
    "forearm": (0.35, (0.050, 0.070)),
    "head": (0.20, (0.090, 0.120)),
}
TARGETS = ("tool", "wrist", "forearm")
FAMILIES: dict[str, float] = {"any": 0.5, "behind": 0.25, "torso_side": 0.25}


@dataclass(frozen=True)
class CrossingConfig:
    """The sampling ranges of the module docstring (SI units)."""

    start_margin_rad: float = 35 * _DEG
    path_margin_rad: float = 20 * _DEG
    wrist_min_sin: float = math.sin(15 * _DEG)
    sigma_min: float = 0.04
    length_m: tuple[float, float] = (0.30, 0.80)
    max_turn_rad: float = 45 * _DEG
    duration_s: tuple[float, float] = (2.0, 4.0)
    limit_fraction: float = 0.7
    speed_m_s: tuple[float, float] = (0.2, 1.6)
    spheres: tuple[int, int] = (1, 3)
    t_hit_fraction: tuple[float, float] = (0.2, 0.9)
    miss_fraction: float = 0.6
    plane_probability: float = 1.0 / 3.0
    plane_gap_m: tuple[float, float] = (0.06, 0.25)
    start_clearance_m: float = 0.05
    early_window_s: float = 0.3
    path_points: int = 41
    avoid_table: bool = True  # rule (e)


@dataclass(frozen=True)
class _Task:
    q0: FloatArray
    T0: FloatArray
    T1: FloatArray
    duration: float


def _unit(rng: np.random.Generator) -> FloatArray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _within(rng: np.random.Generator, axis: FloatArray, max_angle: float) -> FloatArray:
    """Uniform direction within ``max_angle`` of ``axis`` (on the spherical cap)."""
    axis = axis / np.linalg.norm(axis)
    cos_t = rng.uniform(math.cos(max_angle), 1.0)
    phi = rng.uniform(0, 2 * math.pi)
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    s = math.sqrt(max(0.0, 1 - cos_t**2))
    return cos_t * axis + s * (math.cos(phi) * e1 + math.sin(phi) * e2)


def _path_ok(robot: Any, q: FloatArray, cfg: CrossingConfig) -> bool:
    lo, hi = robot.limits.lower + cfg.path_margin_rad, robot.limits.upper - cfg.path_margin_rad
    if np.any(q < lo) or np.any(q > hi) or abs(math.sin(q[4])) < cfg.wrist_min_sin:
        return False
    st = robot.state(q)
    if np.linalg.svd(st.jacobian, compute_uv=False)[-1] < cfg.sigma_min:
        return False
    p = st.tool[:3, 3]
    return p[2] >= 0.03 and math.hypot(p[0], p[1]) >= 0.25


def _sample_task(robot: Any, rng: np.random.Generator, cfg: CrossingConfig) -> _Task | None:
    lo = robot.limits.lower + cfg.start_margin_rad
    hi = robot.limits.upper - cfg.start_margin_rad
    q0 = rng.uniform(lo, hi)
    # Joint 5 uniform over [lo, -20°] ∪ [20°, hi] (drawn directly, no rejection).
    w5 = rng.uniform(20 * _DEG, hi[4])
    q0[4] = w5 if rng.random() < 0.5 else -w5
    st = robot.state(q0)
    p0 = st.tool[:3, 3]
    if not (0.05 <= p0[2] <= 0.75 and 0.30 <= math.hypot(p0[0], p0[1]) <= 0.80):
        return None
    if st.frames[5][2, 3] < 0.15 or not _path_ok(robot, q0, cfg):
        return None
    # u uniform on the sphere restricted to |u_z| ≤ 0.5 (z uniform: exact, no rejection).
    uz, az = rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi)
    u = np.array(
        [math.sqrt(1 - uz * uz) * math.cos(az), math.sqrt(1 - uz * uz) * math.sin(az), uz]
    )
    T0 = np.array(st.tool)
    T1 = np.eye(4)
    T1[:3, 3] = p0 + rng.uniform(*cfg.length_m) * u
    T1[:3, :3] = so3_exp(_unit(rng) * rng.uniform(0, cfg.max_turn_rad)) @ T0[:3, :3]
    duration = float(rng.uniform(*cfg.duration_s))
    ref = LinePoseReference(T0, T1, duration)
    times = np.linspace(0.0, duration, cfg.path_points)
    qs = [q0]
    for t in times[1:]:
        q = _continue_ik(robot, ref.sample(float(t)).pose, qs[-1])
        if q is None:
            return None
        if np.max(np.abs(q - qs[-1])) > 0.25 or not _path_ok(robot, q, cfg):
            return None
        qs.append(q)
    # Joint velocity / acceleration the LSPB timing asks of this path (finite differences).
    dt = times[1] - times[0]
    dq = np.diff(np.array(qs), axis=0) / dt
    ddq = np.diff(dq, axis=0) / dt
    if np.any(np.abs(dq) > cfg.limit_fraction * robot.limits.velocity):
        return None
    if np.any(np.abs(ddq) > cfg.limit_fraction * robot.limits.acceleration):
        return None
    return _Task(q0=q0, T0=T0, T1=T1, duration=duration)


def _continue_ik(robot: Any, T: FloatArray, q: FloatArray) -> FloatArray | None:
    """The tracking branch's IK of ``T`` from ``q`` (tolerance 1e-9, 20 Newton steps)."""
    return continue_ik(robot, T, q, tol=1e-9, iterations=20)


def _mapping(task: _Task, name: str, description: str) -> dict[str, Any]:
    rpy = _rpy(task.T1[:3, :3])
    return {
        "name": name,
        "description": description,
        "robot": ROBOT,
        "period_s": PERIOD_S,
        "delay_samples": DELAY_SAMPLES,
        "task": {
            "start": {"q_deg": [round(float(v) / _DEG, 6) for v in task.q0]},
            "goal": {
                "position_mm": [round(float(v) * 1e3, 4) for v in task.T1[:3, 3]],
                "rpy_deg": [round(float(v) / _DEG, 6) for v in rpy],
            },
            "duration_s": round(task.duration, 4),
        },
        "goal_tolerance": {"position_m": 1.0e-3, "orientation_rad": 0.1},
        "max_time_s": round(task.duration + 10.0, 4),
        "smoke_time_s": round(task.duration, 4),
    }


def _rpy(R: FloatArray) -> FloatArray:
    """Roll-pitch-yaw (fixed x, y, z) of R, the inverse of ``scenarios.rpy_matrix``."""
    p = math.asin(-max(-1.0, min(1.0, R[2, 0])))
    if abs(math.cos(p)) > 1e-9:
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    else:
        r = math.atan2(-R[1, 2], R[1, 1])
        y = 0.0
    return np.array([r, p, y])


def _nominal(raw: dict[str, Any], robot: Any) -> Any:
    from hrc_sim.runner import run_scenario
    from hrc_sim.scenarios import scenario_from_mapping

    scn = scenario_from_mapping({**raw, "obstacles": {}}, raw["name"])
    return run_scenario(scn, "none", max_time_s=scn.duration_s + 0.5, robot=robot)


def _capsule_index(robot: Any, name: str) -> int:
    return [c.name for c in robot.capsules].index(name)


def _choose(rng: np.random.Generator, table: dict[str, float]) -> str:
    keys = list(table)
    p = np.array([table[k] for k in keys], dtype=float)
    return keys[int(rng.choice(len(keys), p=p / p.sum()))]


def _sphere(
    rng: np.random.Generator, nominal: Any, robot: Any, cfg: CrossingConfig, duration: float
) -> dict[str, Any]:
    kind = _choose(rng, {k: v[0] for k, v in SPHERE_KINDS.items()})
    radius = float(rng.uniform(*SPHERE_KINDS[kind][1]))
    target = TARGETS[int(rng.integers(len(TARGETS)))]
    t_hit = float(rng.uniform(*cfg.t_hit_fraction)) * duration
    k = round(t_hit / PERIOD_S)
    k = min(max(k, 1), len(nominal.t) - 2)
    fore, wrist = _capsule_index(robot, "forearm"), _capsule_index(robot, "wrist_tool")

    def point(i: int, s: float) -> tuple[FloatArray, float]:
        segs = robot.state(nominal.q[i]).capsule_segments
        if target == "tool":
            return np.array(segs[wrist, 1]), float(robot.capsule_radii[wrist])
        if target == "wrist":
            return np.array(segs[wrist, 0]), float(robot.capsule_radii[wrist])
        a, b = segs[fore]
        return np.array(a + s * (b - a)), float(robot.capsule_radii[fore])

    s_f = float(rng.uniform(0.1, 0.9))
    p, r_cap = point(k, s_f)
    v_point = (point(k + 1, s_f)[0] - point(k - 1, s_f)[0]) / (2 * PERIOD_S)
    family = _choose(rng, FAMILIES)
    if family == "behind" and np.linalg.norm(v_point) > 1e-3:
        d = _within(rng, v_point, 35 * _DEG)
    elif family == "torso_side":
        inward = -np.array([p[0], p[1], 0.0])
        d = _within(rng, inward, 35 * _DEG)
    else:
        family = "any"
        d = _unit(rng)
        while abs(d[2]) > 0.8:
            d = _unit(rng)
    speed = float(rng.uniform(*cfg.speed_m_s))
    perp = np.cross(d, _unit(rng))
    perp /= np.linalg.norm(perp)
    miss = float(rng.uniform(0, cfg.miss_fraction * (radius + r_cap)))
    through = p + miss * perp
    c0 = through - d * speed * t_hit
    return {
        "name": f"{kind}_{target}",
        "center_mm": [round(float(v) * 1e3, 3) for v in c0],
        "radius_mm": round(radius * 1e3, 3),
        "velocity_mm_s": [round(float(v) * 1e3, 3) for v in d * speed],
        "_meta": {
            "kind": kind,
            "target": target,
            "t_hit_s": round(t_hit, 4),
            "speed_m_s": round(speed, 4),
            "family": family,
            "miss_m": round(miss, 4),
        },
    }


def _plane(
    rng: np.random.Generator, nominal: Any, robot: Any, cfg: CrossingConfig
) -> dict[str, Any] | None:
    from hrc_kinematics.geometry import capsule_plane
    from hrc_kinematics.obstacles import Plane

    tools = np.array([robot.fk(q)[:3, 3] for q in nominal.q])
    mean = tools.mean(axis=0)
    az0 = math.atan2(mean[1], mean[0])
    for _ in range(10):
        az = az0 + rng.uniform(-45 * _DEG, 45 * _DEG)
        n = -np.array([math.cos(az), math.sin(az), 0.0])  # toward the base
        # Signed capsule distance to the plane n·x + 0 = 0, minimized over the motion.
        probe = Plane(n, 0.0)
        dmin = np.inf
        for q in nominal.q:
            st = robot.state(q)
            segs = st.capsule_segments
            dist = capsule_plane(segs[:, 0], segs[:, 1], st.capsule_radii, probe).distance
            dmin = min(dmin, float(np.min(dist)))
        gap = float(rng.uniform(*cfg.plane_gap_m))
        offset = gap - dmin  # plane n·x + offset = 0 has the motion `gap` in front of it
        if offset < 0.25:  # the base axis (x = 0) must be ≥ 0.25 m in front
            continue
        point = -offset * n
        return {
            "name": "torso",
            "normal": [round(float(v), 6) for v in n],
            "point_mm": [round(float(v) * 1e3, 3) for v in point],
            "_meta": {"gap_m": round(gap, 4)},
        }
    return None


def _check(raw: dict[str, Any], robot: Any, cfg: CrossingConfig) -> tuple[bool, float, float]:
    """(keep?, plain-tracking between-samples min separation, start separation)."""
    from hrc_sim.metrics import surface_distance
    from hrc_sim.runner import between_samples_min_distance, run_scenario
    from hrc_sim.scenarios import scenario_from_mapping

    scn = scenario_from_mapping(raw, raw["name"])
    if scn.spheres and _hits_static(scn, robot, cfg):
        return False, math.nan, math.nan
    run = run_scenario(scn, "none", max_time_s=scn.duration_s + 0.5, robot=robot)
    start = float(run.distance[0])
    if start < cfg.start_clearance_m:
        return False, math.nan, start
    if scn.spheres:
        early = run.t <= cfg.early_window_s
        for i in np.flatnonzero(early):
            st = robot.state(run.q[i])
            obs = scn.obstacles_at(float(run.t[i]))
            obs = dataclasses.replace(obs, planes=())
            if (
                surface_distance(st.capsule_segments, st.capsule_radii, obs)
                < cfg.start_clearance_m
            ):
                return False, math.nan, start
    d = between_samples_min_distance(run)
    return d < 0.0, d, start


def _hits_static(scn: Any, robot: Any, cfg: CrossingConfig) -> bool:
    """Rule (d): some sphere within ``start_clearance_m`` of a capsule no joint moves."""
    from hrc_kinematics.geometry import capsule_sphere

    static = [i for i in range(len(robot.capsules)) if i not in robot.moving_capsules]
    if not static:
        return False
    seg = robot.state(np.zeros(robot.n)).capsule_segments[static]  # the same at every q
    times = np.arange(0.0, scn.max_time_s + 1e-9, 0.01)
    for t in times:
        obs = scn.obstacles_at(float(t))
        d = capsule_sphere(seg[:, 0], seg[:, 1], robot.capsule_radii[static], obs.centers,
                           obs.radii).distance  # fmt: skip
        if float(np.min(d)) < cfg.start_clearance_m:
            return True
    return False


def table_slab() -> tuple[FloatArray, FloatArray]:
    """(lower, upper) corners (m, base frame) of the table top the robot stands on."""
    from hrc_sim.camera.scene import Scene

    scene = Scene()
    x0, x1, y0, y1 = scene.table_bounds_xy
    top = scene.table_top_z_m
    return (np.array([x0, y0, top - scene.table_thickness_m]), np.array([x1, y1, top]))


def through_table(spheres: list[dict[str, Any]], until_s: float, step_s: float = 0.005) -> bool:
    """Rule (e): some sphere (scenario mapping, mm) overlaps the table slab in [0, until_s]."""
    lo, hi = table_slab()
    t = np.arange(0.0, until_s + 1e-9, step_s)[:, None]
    for s in spheres:
        c = 1e-3 * np.asarray(s["center_mm"], dtype=float) + t * 1e-3 * np.asarray(
            s.get("velocity_mm_s", (0.0, 0.0, 0.0)), dtype=float
        )
        gap = np.linalg.norm(c - np.clip(c, lo, hi), axis=1)  # centre to the box
        if float(gap.min()) < 1e-3 * float(s["radius_mm"]):
            return True
    return False


def _strip(d: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if k != "_meta"}


def iter_crossings(
    seed: int, cfg: CrossingConfig | None = None, robot: Any = None
) -> Iterator[dict[str, Any]]:
    """Kept scenario mappings of one seed, in order (endless)."""
    cfg = cfg or CrossingConfig()
    robot = robot if robot is not None else load_robot(ROBOT)
    attempt = 0
    index = 0
    while True:
        rng = np.random.default_rng([seed, attempt])
        attempt += 1
        task = _sample_task(robot, rng, cfg)
        if task is None:
            continue
        name = f"crossing_s{seed}_{index:03d}"
        raw = _mapping(task, name, "")
        nominal = _nominal(raw, robot)
        n_spheres = int(rng.integers(cfg.spheres[0], cfg.spheres[1] + 1))
        spheres = [_sphere(rng, nominal, robot, cfg, task.duration) for _ in range(n_spheres)]
        plane = _plane(rng, nominal, robot, cfg) if rng.random() < cfg.plane_probability else None
        raw["obstacles"] = {"spheres": [_strip(s) for s in spheres]}
        if plane is not None:
            raw["obstacles"]["planes"] = [_strip(plane)]
        if cfg.avoid_table and through_table(raw["obstacles"]["spheres"], raw["max_time_s"]):
            continue
        keep, d_none, d_start = _check(raw, robot, cfg)
        if not keep:
            continue
        speeds = [s["_meta"]["speed_m_s"] for s in spheres]
        raw["description"] = (
            f"random crossing (seed {seed}, attempt {attempt - 1}): {n_spheres} sphere(s) at "
            f"{', '.join(f'{v:.2f}' for v in speeds)} m/s"
            + (", torso plane" if plane is not None else "")
            + "; plain tracking penetrates"
        )
        raw["controller"] = {"none": {}, "clikfr": {}, "nmpc": {}}
        raw["extra"] = {
            "generator": "hrc_sim.crossings",
            "family": FAMILY if cfg.avoid_table else 1,
            "seed": int(seed),
            "attempt": attempt - 1,
            "spheres": [s["_meta"] for s in spheres],
            "plane": None if plane is None else plane["_meta"],
            "max_speed_m_s": max(speeds),
            "none_min_separation_m": round(d_none, 5),
            "start_separation_m": round(d_start, 5),
        }
        index += 1
        yield raw


def generate(seed: int, count: int, cfg: CrossingConfig | None = None) -> list[dict[str, Any]]:
    """``count`` kept scenario mappings of ``seed`` (see the module docstring)."""
    if count < 0:
        raise ValueError(f"count must be ≥ 0, got {count}")
    it = iter_crossings(seed, cfg)
    return [next(it) for _ in range(count)]


def write(raw: dict[str, Any], out_dir: str | Path) -> Path:
    """Write one scenario mapping as ``<out_dir>/<name>.yaml``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{raw['name']}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False, default_flow_style=None, width=100))
    return path
