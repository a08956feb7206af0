"""The avoidance node's step schedule (pure): steps follow model arrivals at the camera's rate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hrc_avoidance.ros.schedule import ModelSync, model_is_fresh

T = 1 / 30


def _simulate(sync: ModelSync, arrivals: np.ndarray, t_end: float) -> list[float]:
    """Step times of a timer + model-callback loop (the node's two entry points)."""
    steps: list[float] = []
    timer_due, k = 0.0, 0
    while True:
        t_model = arrivals[k] if k < len(arrivals) else math.inf
        now = min(timer_due, t_model)
        if now > t_end:
            return steps
        go = sync.on_model(now) if t_model <= timer_due else sync.on_timer(now)
        if t_model <= timer_due:
            k += 1
        elif not go:
            timer_due = now + sync.period_s  # a timer that fired early just re-arms
        if go:
            steps.append(now)
            timer_due = now + sync.stepped(now)


def _waits(sync: ModelSync, arrivals: np.ndarray) -> np.ndarray:
    steps = np.array(_simulate(sync, arrivals, arrivals[-1] + 0.5))
    locked = arrivals[arrivals > 1.0]  # the first second: timer steps before models come
    used = np.searchsorted(steps, locked)  # first step at or after each arrival
    ok = used < steps.size
    return steps[used[ok]] - locked[ok]


def test_steps_follow_jittery_30_hz_models_without_waiting_and_keep_the_rate():
    rng = np.random.default_rng(0)
    # 30 Hz camera, 10 ms pipeline, ±4 ms perception jitter (measured in hrc demo).
    arrivals = 0.5 + np.arange(300) * T + 0.010 + rng.uniform(-0.004, 0.004, 300)
    wait = _waits(ModelSync(T), arrivals)
    assert np.mean(wait == 0.0) >= 0.95  # acted on as they arrive (a free timer: ~1/3)
    assert np.percentile(wait, 99) < 0.010
    assert np.mean(_waits(ModelSync(T, min_frac=0.9, max_frac=1.1), arrivals) == 0.0) < 0.5
    steps = np.array(_simulate(ModelSync(T), arrivals, 10.5))
    during = np.diff(steps[(steps > 0.6) & (steps < 10.4)])
    assert during.min() >= 0.7 * T - 1e-9 and during.max() <= 1.2 * T + 1e-9
    assert during.size / during.sum() == pytest.approx(30.0, rel=0.01)


def test_without_models_the_next_step_comes_once_at_1_2_t_then_every_t():
    sync = ModelSync(T)
    steps = np.array(_simulate(sync, np.array([0.0]), 0.5))
    gaps = np.diff(steps)
    assert gaps[0] == pytest.approx(1.2 * T)
    assert np.allclose(gaps[1:], T)


def test_a_disabled_sync_is_a_plain_timer():
    arrivals = 0.013 + np.arange(30) * T
    steps = np.array(_simulate(ModelSync(T, enabled=False), arrivals, 1.0))
    assert np.allclose(np.diff(steps), T)
    assert np.allclose(steps, np.arange(steps.size) * T)  # models never moved a step


def test_a_model_is_fresh_only_if_it_stays_young_over_the_next_period():
    assert model_is_fresh(0.05, T, 0.1)
    assert not model_is_fresh(0.07, T, 0.1)
    assert not model_is_fresh(math.inf, T, 0.1)


def test_sync_rejects_windows_that_do_not_contain_one_period():
    with pytest.raises(ValueError, match="min_frac"):
        ModelSync(T, min_frac=1.1)
    with pytest.raises(ValueError, match="period"):
        ModelSync(0.0)
