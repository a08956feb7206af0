"""Sphere tracks across frames: Hungarian association and a constant-velocity Kalman filter.

Spheres are re-fitted every frame, so a "track" follows whichever sphere lands near the same
place on the limb. Each frame the tracks are predicted to the new stamp, associated to the new
centres with ``scipy.optimize.linear_sum_assignment`` on centre distance (pairs farther than
the gate are forbidden), updated, and unmatched spheres start new tracks. The filter is the
same 2-state (position, velocity) Kalman filter on each axis, with white-acceleration process
noise; the reported velocity is the filtered one, the reported centre the measured one (the
filtered position lags a moving arm; a controller must not be handed a stale centre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

__all__ = ["SphereTracker", "TrackOutput"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TrackOutput:
    """Per-sphere track results, in the order of the spheres passed to ``update``.

    Attributes:
        ids: (k,) track ids.
        velocities: (k, 3) filtered velocities (m/s); zero for a new track.
        ages: (k,) frames each track has been observed.
    """

    ids: NDArray[np.int64]
    velocities: FloatArray
    ages: NDArray[np.int64]


class SphereTracker:
    """Keeps sphere tracks (ids, filtered positions and velocities) between frames.

    Attributes:
        gate_m: largest distance (m) between a predicted track and a new sphere to associate.
        max_missed: frames a track may go unobserved before it is dropped.
        meas_noise_m: σ of a measured centre (m).
        accel_noise: spectral density q of the white acceleration ((m/s²)²·s).
    """

    def __init__(
        self,
        gate_m: float,
        max_missed: int,
        meas_noise_m: float,
        accel_noise: float,
    ) -> None:
        if gate_m <= 0 or max_missed < 0 or meas_noise_m <= 0 or accel_noise <= 0:
            raise ValueError(
                f"tracker needs gate > 0, max_missed >= 0, noises > 0; got {gate_m}, "
                f"{max_missed}, {meas_noise_m}, {accel_noise}"
            )
        self.gate_m = gate_m
        self.max_missed = max_missed
        self.meas_noise_m = meas_noise_m
        self.accel_noise = accel_noise
        self.reset()

    def reset(self) -> None:
        """Forget every track."""
        self._x = np.zeros((0, 3))  # position
        self._v = np.zeros((0, 3))  # velocity
        self._P = np.zeros((0, 2, 2))  # shared per-axis covariance [[pp, pv], [vp, vv]]
        self._ids = np.zeros(0, dtype=np.int64)
        self._missed = np.zeros(0, dtype=np.int64)
        self._age = np.zeros(0, dtype=np.int64)
        self._stamp: float | None = None
        self._next_id = 0

    @property
    def n_tracks(self) -> int:
        """Live tracks (observed or coasting)."""
        return int(self._ids.shape[0])

    def update(self, centers: FloatArray, stamp: float) -> TrackOutput:
        """Advance the tracks to ``stamp`` (s) and fold in this frame's sphere centres (k, 3)."""
        z = np.asarray(centers, dtype=float).reshape(-1, 3)
        dt = 0.0 if self._stamp is None else float(stamp - self._stamp)
        if dt < 0:  # time went backwards (bag restarted): start over
            self.reset()
            dt = 0.0
        self._stamp = float(stamp)
        self._predict(dt)
        k, m = z.shape[0], self._x.shape[0]
        match_track = np.full(k, -1, dtype=np.int64)
        if k and m:
            cost = np.linalg.norm(z[:, None, :] - self._x[None, :, :], axis=2)
            big = 1e6
            rows, cols = linear_sum_assignment(np.where(cost <= self.gate_m, cost, big))
            ok = cost[rows, cols] <= self.gate_m
            match_track[rows[ok]] = cols[ok]
        matched = match_track >= 0
        self._correct(match_track[matched], z[matched])
        observed = np.zeros(m, dtype=bool)
        observed[match_track[matched]] = True
        self._missed[~observed] += 1
        self._missed[observed] = 0
        self._age[observed] += 1
        new = np.nonzero(~matched)[0]
        new_slots = self._spawn(z[new])
        match_track[new] = new_slots
        out = TrackOutput(
            self._ids[match_track].copy(),
            self._v[match_track].copy(),
            self._age[match_track].copy(),
        )
        keep = self._missed <= self.max_missed
        for name in ("_x", "_v", "_P", "_ids", "_missed", "_age"):
            setattr(self, name, getattr(self, name)[keep])
        return out

    # Private methods.

    def _predict(self, dt: float) -> None:
        if dt <= 0 or self._x.shape[0] == 0:
            return
        self._x = self._x + self._v * dt
        F = np.array([[1.0, dt], [0.0, 1.0]])
        q = self.accel_noise
        Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        self._P = F @ self._P @ F.T + Q

    def _correct(self, slots: NDArray[np.int64], z: FloatArray) -> None:
        if slots.size == 0:
            return
        P = self._P[slots]
        s = P[:, 0, 0] + self.meas_noise_m**2
        K = P[:, :, 0] / s[:, None]  # (n, 2) gains for position, velocity
        innov = z - self._x[slots]
        self._x[slots] += K[:, :1] * innov
        self._v[slots] += K[:, 1:] * innov
        I_KH = np.zeros_like(P)
        I_KH[:, 0, 0] = 1 - K[:, 0]
        I_KH[:, 1, 0] = -K[:, 1]
        I_KH[:, 1, 1] = 1.0
        self._P[slots] = I_KH @ P

    def _spawn(self, z: FloatArray) -> NDArray[np.int64]:
        n = z.shape[0]
        start = self._x.shape[0]
        P0 = np.array([[self.meas_noise_m**2, 0.0], [0.0, 1.0]])  # velocity σ 1 m/s a priori
        self._x = np.vstack([self._x, z])
        self._v = np.vstack([self._v, np.zeros((n, 3))])
        self._P = np.concatenate([self._P, np.repeat(P0[None], n, axis=0)])
        self._ids = np.concatenate([self._ids, np.arange(self._next_id, self._next_id + n)])
        self._next_id += n
        self._missed = np.concatenate([self._missed, np.zeros(n, dtype=np.int64)])
        self._age = np.concatenate([self._age, np.ones(n, dtype=np.int64)])
        return np.arange(start, start + n, dtype=np.int64)
