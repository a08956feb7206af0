"""Plots of one run (matplotlib Agg), like thesis Fig. 5.6–5.8 and 5.30.

Distance vs time, joint q/q̇/q̈ with their limits, and a strip of snapshots of the arm
capsules and the obstacles.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hrc_sim.runner import RunResult

__all__ = ["plot_distance", "plot_joints", "plot_run", "plot_snapshots"]


def plot_distance(run: RunResult, path: Path) -> Path:
    """Closest surface distance (mm) vs time, zero line marked."""
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.plot(run.t, run.distance * 1e3, lw=1.5)
    ax.axhline(0.0, color="r", lw=0.8, ls="--")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("closest surface distance (mm)")
    m = run.metrics
    ax.set_title(
        f"{m.scenario} · {m.controller} · min {m.min_distance_m * 1e3:.1f} mm", fontsize=9
    )
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_joints(run: RunResult, path: Path) -> Path:
    """Joint angles, velocities and accelerations vs time with their limits (dashed)."""
    fig, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
    lim = run.limits
    data = (
        (run.q, lim.lower, lim.upper, "angle (rad)"),
        (run.dq, -lim.velocity, lim.velocity, "velocity (rad/s)"),
        (run.ddq, -lim.acceleration, lim.acceleration, "acceleration (rad/s²)"),
    )
    for ax, (y, lo, hi, label) in zip(axes, data, strict=True):
        for j in range(y.shape[1]):
            (line,) = ax.plot(run.t, y[:, j], lw=1.0, label=f"q{j + 1}")
            ax.axhline(hi[j], color=line.get_color(), lw=0.5, ls="--")
            ax.axhline(lo[j], color=line.get_color(), lw=0.5, ls="--")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=6, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _circle(ax, c, r, **kw) -> None:
    th = np.linspace(0, 2 * np.pi, 40)
    ax.plot(c[0] + r * np.cos(th), c[1] + r * np.sin(th), **kw)


def plot_snapshots(run: RunResult, path: Path, n: int = 5) -> Path:
    """Top (x–y) and side (x–z or path–z) views of the capsules and obstacles at n instants."""
    idx = np.linspace(0, len(run.t) - 1, n).astype(int)
    fig, axes = plt.subplots(2, n, figsize=(3 * n, 6))
    scn = run.scenario
    radii = np.array([s.radius for s in scn.spheres])
    for col, i in enumerate(idx):
        st = run.robot.state(run.q[i])
        segs, rc = st.capsule_segments, st.capsule_radii
        for row, (u, v) in enumerate(((0, 1), (0, 2))):
            ax = axes[row, col]
            for s, r in zip(segs, rc, strict=True):
                ax.plot(
                    s[:, u],
                    s[:, v],
                    "-",
                    color="tab:blue",
                    lw=max(1.0, r * 150),
                    alpha=0.35,
                    solid_capstyle="round",
                )
                ax.plot(s[:, u], s[:, v], "o-", color="tab:blue", lw=1, ms=2)
            tool = st.tool[:3, 3]
            ax.plot(tool[u], tool[v], "k^", ms=4)
            for c, r in zip(run.centers[i], radii, strict=True):
                _circle(ax, c[[u, v]], r, color="tab:red", lw=1)
            for pl in scn.planes:
                nrm, off = pl.plane.normal, pl.plane.offset
                t = np.linspace(-1.5, 1.5, 2)
                p0 = -off * nrm
                d = np.array([-nrm[v], nrm[u]])
                if np.linalg.norm(d) > 1e-6:
                    d = d / np.linalg.norm(d)
                    ax.plot(p0[u] + t * d[0], p0[v] + t * d[1], color="tab:orange", lw=1)
            ax.set_aspect("equal")
            ax.set_xlim(-1.0, 1.0)
            ax.set_ylim(-1.0, 1.0) if row == 0 else ax.set_ylim(-0.2, 1.3)
            ax.set_title(f"t = {run.t[i]:.2f} s, d = {run.distance[i] * 1e3:.0f} mm", fontsize=8)
            ax.tick_params(labelsize=6)
            ax.set_xlabel("x (m)", fontsize=7)
            ax.set_ylabel("y (m)" if row == 0 else "z (m)", fontsize=7)
    fig.suptitle(
        f"{run.metrics.scenario} · {run.metrics.controller} (top: x–y, bottom: x–z)", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_run(run: RunResult, directory: str | Path, stem: str | None = None) -> list[Path]:
    """Write distance, joints and snapshot PNGs for one run into ``directory``."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    m = run.metrics
    stem = stem or f"{m.scenario}_{m.controller}_v{m.speed_mm_s or 0:g}_d{m.delay_samples}"
    return [
        plot_distance(run, d / f"{stem}_distance.png"),
        plot_joints(run, d / f"{stem}_joints.png"),
        plot_snapshots(run, d / f"{stem}_snapshots.png"),
    ]
