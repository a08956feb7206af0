"""The avoidance node's step schedule (pure): a fixed 30 Hz loop phase-locked to the models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hrc_avoidance.ros.schedule import PhaseLock, PhaseTracker, model_is_fresh

T = 1 / 30
EPS = 0.04


def _simulate(lock: PhaseLock, arrivals, t_end: float, *, t0: float = 0.0, servo=(),
              rng=None, publish_s: float = 0.001) -> np.ndarray:  # fmt: skip
    """Step times of the node's loop: model callbacks, joint-state callbacks and the timer.

    The timer fires up to 0.5 ms late (executor latency); the command goes out ``publish_s``
    after the step; a servo tick's joint state arrives 0.5 ms after the tick. A model may
    bring the step forward (``PhaseLock.early_step``, as the node's model callback does).
    """
    rng = rng or np.random.default_rng(0)
    models, js = list(arrivals), [t + 0.0005 for t in servo]
    i = j = 0
    due, steps = t0, []
    while True:
        tm = models[i] if i < len(models) else math.inf
        ts = js[j] if j < len(js) else math.inf
        now = min(tm, ts, due)
        if now > t_end:
            return np.array(steps)
        if now == tm:
            lock.on_model(tm)
            i += 1
            due = min(due, lock.early_step(tm))  # the node's _on_model
        elif now == ts:
            lock.on_servo(ts)
            j += 1
            due = min(due, lock.early_step(ts))  # the node's _on_js
        else:
            steps.append(now)
            due = now + lock.step(now) + rng.uniform(0.0, 0.0005)
            lock.published(now + publish_s)


def _camera(rng, n: int = 450, rate_hz: float = 30.0, start: float = 0.3) -> np.ndarray:
    """Model arrivals: a camera at ``rate_hz``, 10 ms pipeline, ±4 ms perception jitter."""
    return start + np.arange(n) / rate_hz + 0.010 + rng.uniform(-0.004, 0.004, n)


def _lag(steps: np.ndarray, arrivals: np.ndarray) -> np.ndarray:
    """Time from the newest model arrival to each step."""
    k = np.searchsorted(arrivals, steps, side="right") - 1  # a step at its model: lag 0
    return np.where(k >= 0, steps - arrivals[np.maximum(k, 0)], np.inf)


def _lock_time(steps: np.ndarray, arrivals: np.ndarray) -> float:
    """The first step after which every step follows its model by 0-18 ms (not a period)."""
    lag = _lag(steps, arrivals)
    bad = np.nonzero(~((lag >= 0) & (lag <= 0.018)))[0]
    return float(steps[bad.max() + 1]) if bad.size else float(steps[0])


def _per_servo_period(steps: np.ndarray, ticks: np.ndarray, publish_s: float = 0.0013):
    """New commands each servo period gets (command received 0.3 ms after its publish)."""
    return np.histogram(steps + publish_s, bins=ticks)[0]


@pytest.mark.parametrize("seed", range(12))
def test_the_loop_locks_a_few_ms_after_jittery_models_from_any_initial_phase(seed):
    rng = np.random.default_rng(seed)
    arrivals = _camera(rng)
    lock = PhaseLock(T, max_adjust=EPS)
    steps = _simulate(lock, arrivals, 14.0, t0=rng.uniform(0, T), rng=rng)
    periods = np.diff(steps)
    # Every single period stays within [1 − ε, 1 + ε]·T (+ the 0.5 ms timer latency).
    assert periods.min() >= (1 - EPS) * T - 0.0005 and periods.max() <= (1 + EPS) * T + 0.0005
    lag = _lag(steps, arrivals)
    # After its model, by less than 18 ms, within ~36 periods of the first model.
    assert _lock_time(steps, arrivals) - arrivals[0] <= 1.2
    steady = lag[steps > 4.0]
    assert np.all(steady >= 0.0)  # no model missed the step it was meant for
    assert np.median(steady) <= 0.008 and np.percentile(steady, 99) <= 0.013
    dev = np.abs(np.diff(steps[steps > 4.0]) / T - 1)
    assert np.percentile(dev, 99) <= 0.03
    assert np.mean(periods[steps[1:] > 4.0]) == pytest.approx(T, rel=1e-3)


def test_the_lag_learns_the_jitter_quantile():
    """Wider jitter → a later step (so late models still make it), narrow → an earlier one."""
    lags = {}
    for half_width in (0.001, 0.006):
        rng = np.random.default_rng(1)
        arrivals = 0.3 + np.arange(450) * T + 0.010 + rng.uniform(-half_width, half_width, 450)
        lock = PhaseLock(T)
        steps = _simulate(lock, arrivals, 14.0, rng=rng)
        lag = _lag(steps, arrivals)[steps > 6.0]
        assert np.all(lag >= 0)
        lags[half_width] = np.median(lag)
    assert lags[0.001] < 0.004 < lags[0.006]


def test_without_models_the_loop_keeps_exactly_t():
    lock = PhaseLock(T)
    steps = _simulate(lock, [], 3.0, t0=0.0123)
    np.testing.assert_allclose(np.diff(steps), T, atol=0.0006)  # timer latency only
    assert steps[-1] == pytest.approx(0.0123 + (steps.size - 1) * T, abs=0.0006)  # no drift


def test_when_models_stop_the_loop_keeps_its_phase_and_t():
    rng = np.random.default_rng(2)
    arrivals = _camera(rng, n=120)  # 4 s of models, then none
    lock = PhaseLock(T)
    steps = _simulate(lock, arrivals, 8.0, rng=rng)
    later = steps[steps > arrivals[-1] + 3 * T + T]
    assert not lock.locked
    np.testing.assert_allclose(np.diff(later), T, atol=0.0006)


@pytest.mark.parametrize("rate_hz", [15.0, 60.0, 25.0, 31.0])
def test_a_camera_at_another_rate_is_not_chased(rate_hz):
    rng = np.random.default_rng(3)
    arrivals = _camera(rng, n=int(12 * rate_hz), rate_hz=rate_hz)
    lock = PhaseLock(T)
    steps = _simulate(lock, arrivals, 12.0, t0=0.005, rng=rng)
    assert not lock.locked
    np.testing.assert_allclose(np.diff(steps), T, atol=0.0006)


def test_a_camera_a_little_off_30_hz_is_followed():
    rng = np.random.default_rng(4)
    arrivals = _camera(rng, rate_hz=30.0 * 1.004)  # 0.4 % fast: within the 1 % tolerance
    lock = PhaseLock(T)
    steps = _simulate(lock, arrivals, 14.0, rng=rng)
    assert lock.locked
    lag = _lag(steps, arrivals)[steps > 5.0]
    assert np.all((lag >= 0) & (lag <= 0.014))


def test_an_odd_first_interval_does_not_delay_the_lock():
    """The first two frames of a replay came 8 ms apart (hrc demo): lock as without them."""
    rng = np.random.default_rng(9)
    arrivals = np.concatenate(
        [[0.3], 0.308 + np.arange(300) * T + rng.uniform(-0.004, 0.004, 300)]
    )
    lock = PhaseLock(T)
    steps = _simulate(lock, arrivals, 8.0, t0=0.306, rng=rng)  # steps 2 ms before the models
    assert 0.3 < _lock_time(steps, arrivals) - 0.3 <= 0.8  # a biased span rate: 1.1 s


def test_a_camera_restart_at_a_new_phase_is_reacquired():
    rng = np.random.default_rng(5)
    a = _camera(rng, n=150)
    b = a[-1] + 0.5 + 0.013 + np.arange(200) * T + rng.uniform(-0.004, 0.004, 200)
    arrivals = np.concatenate([a, b])
    lock = PhaseLock(T)
    steps = _simulate(lock, arrivals, b[-1], rng=rng)
    lag = _lag(steps, arrivals)[steps > b[0] + 1.5]
    assert np.all((lag >= 0) & (lag <= 0.014))


@pytest.mark.parametrize("offset_ms", [-2.0, 0.0, 1.0, 2.0, 4.0])
def test_commands_stay_clear_of_the_servo_ticks_so_each_servo_period_gets_one(offset_ms):
    """A 30 Hz servo whose tick falls where the commands would land (by ``offset_ms``)."""
    bad = {}
    for guard in (0.0, 0.003):
        counts = []
        for seed in range(4):
            rng = np.random.default_rng(seed)
            arrivals = _camera(rng)
            # Where an unguarded lock publishes: mean arrival + lag (≈ 5.5 ms) + 1 ms.
            ticks = 0.3 + 0.010 + 0.0055 + 0.001 + offset_ms * 1e-3 + np.arange(-9, 450) * T
            lock = PhaseLock(T, servo_guard_s=guard)
            steps = _simulate(lock, arrivals, 14.0, t0=rng.uniform(0, T), servo=ticks, rng=rng)
            per = _per_servo_period(steps, ticks[(ticks > 6.0) & (ticks < 14.0)])
            counts.append(int(np.sum(per != 1)))
        bad[guard] = counts
    assert bad[0.003] == [0, 0, 0, 0]  # one new command every servo period
    if offset_ms in (0.0, 1.0):
        assert min(bad[0.0]) > 0  # unguarded, jitter flips commands between servo periods


@pytest.mark.parametrize("servo_hz", [50.0, 100.0, 125.0, 250.0])
def test_a_servo_at_another_rate_does_not_move_the_steps_and_the_models_lock(servo_hz):
    """Joint states at the driver's rate (Elfin: 50 Hz; ros2_control setups 125-250 Hz)."""
    rng = np.random.default_rng(6)
    arrivals = _camera(rng)
    a = PhaseLock(T)
    b = PhaseLock(T)
    steps_a = _simulate(a, arrivals, 6.0, rng=np.random.default_rng(0))
    ticks = 0.0007 + np.arange(0, 6.0, 1 / servo_hz)
    steps_b = _simulate(b, arrivals, 6.0, servo=ticks, rng=np.random.default_rng(0))
    assert not b.servo.locked(6.0)
    np.testing.assert_allclose(steps_a, steps_b)
    assert b.locked and _lock_time(steps_b, arrivals) < 3.0


def test_max_adjust_zero_is_a_plain_timer():
    rng = np.random.default_rng(7)
    lock = PhaseLock(T, max_adjust=0.0)
    steps = _simulate(lock, _camera(rng), 6.0, t0=0.002, rng=rng)
    np.testing.assert_allclose(np.diff(steps), T, atol=0.0006)


def test_a_stalled_tick_restarts_the_grid_instead_of_bursting():
    lock = PhaseLock(T)
    assert lock.step(0.0) == pytest.approx(T)
    assert lock.step(T + 0.002) == pytest.approx(T - 0.002)  # slightly late: keep the grid
    assert lock.step(5 * T) == pytest.approx(T)  # a stall of 2 periods: new grid from now


def test_the_tracker_sees_the_rate_through_jitter_and_drops():
    rng = np.random.default_rng(8)
    t = 1.0 + np.arange(40) * T + rng.uniform(-0.004, 0.004, 40)
    tr = PhaseTracker(T)
    for x in np.delete(t, [10, 25, 26]):  # three dropped frames
        tr.update(x)
    assert tr.rate_matched() and tr.locked(t[-1])
    assert tr.expected(t[-1] + T) == pytest.approx(1.0 + 40 * T, abs=0.003)
    assert not tr.locked(t[-1] + 4 * T)  # stopped


def test_a_model_is_fresh_only_if_it_stays_young_over_the_next_period():
    assert model_is_fresh(0.05, T, 0.1)
    assert not model_is_fresh(0.07, T, 0.1)
    assert not model_is_fresh(math.inf, T, 0.1)


def test_the_lock_rejects_bad_parameters():
    with pytest.raises(ValueError, match="max_adjust"):
        PhaseLock(T, max_adjust=0.5)
    with pytest.raises(ValueError, match="quantile"):
        PhaseLock(T, quantile=0.2)
    with pytest.raises(ValueError, match="period"):
        PhaseLock(0.0)
    with pytest.raises(ValueError, match="rate_tolerance"):
        PhaseTracker(T, rate_tolerance=0.0)


@pytest.mark.parametrize("offset_ms", [-12.0, -6.0, -2.0, 0.0, 2.0, 6.0, 12.0])
def test_with_known_servo_ticks_the_step_runs_when_the_model_is_in(offset_ms):
    """The scheduled step is the deadline: a model that is in sooner is used at once, or once
    the servo period its command belongs to has begun; every servo period still gets one
    command, and no model misses its step. Without known servo ticks (early off, or none)
    the steps are the phase lock's."""
    waits, bad = {}, {}
    for early in (False, True):
        lags, bad[early] = [], 0
        for seed in range(4):
            rng = np.random.default_rng(seed)
            arrivals = _camera(rng)
            ticks = 0.3 + 0.0165 + offset_ms * 1e-3 + np.arange(-9, 450) * T
            lock = PhaseLock(T, servo_guard_s=0.003, early=early)
            steps = _simulate(lock, arrivals, 14.0, t0=rng.uniform(0, T), servo=ticks, rng=rng)
            per = _per_servo_period(steps, ticks[(ticks > 6.0) & (ticks < 14.0)])
            bad[early] += int(np.sum(per != 1))
            lag = _lag(steps, arrivals)[steps > 6.0]
            assert np.all(lag >= 0.0)
            lags.append(lag)
        waits[early] = np.concatenate(lags)
    # one new command every servo period, as without early steps (both 2 of 960 at +6 ms: a
    # step whose target the keep-out moved reaches it at ≤ ε·T per period, so a few land
    # in the zone meanwhile)
    assert bad[True] <= bad[False] <= (2 if offset_ms == 6.0 else 0)
    # the wait after the model: ~5.5 ms (jitter quantile + margin) scheduled, or until just
    # past the servo tick when that falls where the commands would land (0, 2 ms: then
    # early steps cannot go sooner either); with early steps 0 for a model inside its
    # command's servo period
    for q in (50, 99):
        assert np.percentile(waits[True], q) <= np.percentile(waits[False], q) + 1e-9
    if abs(offset_ms) >= 6.0:
        assert np.median(waits[True]) <= np.median(waits[False]) - 0.002
    if abs(offset_ms) == 12.0:  # the servo tick far from the models: no wait at all
        assert np.median(waits[True]) < 0.0006


def test_early_steps_need_known_servo_ticks():
    rng = np.random.default_rng(3)
    arrivals = _camera(rng)
    plain = _simulate(PhaseLock(T, early=False), arrivals, 6.0, rng=np.random.default_rng(0))
    for lock, servo in (
        (PhaseLock(T), ()),  # no joint states
        (PhaseLock(T), 0.0007 + np.arange(0, 6.0, 1 / 50)),  # Han's driver: 50 Hz
        (PhaseLock(T, servo_guard_s=0.0), 0.0007 + np.arange(0, 6.0, T)),  # keep-out off
    ):
        steps = _simulate(lock, arrivals, 6.0, servo=servo, rng=np.random.default_rng(0))
        np.testing.assert_allclose(steps, plain)


def test_a_model_later_than_the_lag_is_still_used_if_its_servo_tick_allows():
    """One model 9 ms later than any before it: the phase-locked step has gone by, but with
    early steps the step waits for it while its command still makes its servo tick
    (PhaseLock.fire_time); without them that frame is dropped."""
    dropped = {}
    for early in (False, True):
        rng = np.random.default_rng(4)
        arrivals = _camera(rng)
        arrivals[300] += 0.009  # ~10 s in: 9 ms past the others' ±4 ms
        ticks = 0.3 + 0.032 + np.arange(-9, 450) * T  # the tick ~22 ms after the models
        lock = PhaseLock(T, servo_guard_s=0.003, early=early)
        steps = _simulate(lock, arrivals, 14.0, t0=0.005, servo=ticks, rng=rng)
        n = arrivals[arrivals < steps[-1]]  # a step at/after each model, before the next
        used = np.searchsorted(steps, n[:-1]) < np.searchsorted(steps, n[1:])
        dropped[early] = int(np.sum(~used[200:]))
        per = _per_servo_period(steps, ticks[(ticks > 6.0) & (ticks < 14.0)])
        assert np.all(per == 1)
    assert dropped == {False: 1, True: 0}


def test_a_timer_event_queued_before_an_early_step_is_not_a_second_step():
    rng = np.random.default_rng(5)
    arrivals = _camera(rng)
    ticks = 0.3 + 0.0165 + 0.012 + np.arange(-9, 450) * T
    lock = PhaseLock(T, servo_guard_s=0.003)
    steps = _simulate(lock, arrivals, 6.0, t0=0.004, servo=ticks, rng=rng)
    last = steps[-1]
    assert lock.last_step == last and lock._lag > 0
    assert lock.stale_timer(last + 0.001)  # the executor's already queued timer event
    assert not lock.stale_timer(lock.fire_time(last + 0.001))  # the step's own time
    assert not lock.stale_timer(last + 0.6 * T)


def test_with_late_models_early_steps_drop_fewer_and_keep_one_command_per_servo_period():
    """3 % of the models 3-20 ms late (a loaded machine), every 5.5 ms of servo phase: early
    steps (and a late model waiting for its servo tick) drop fewer frames than the plain
    lock and move no more commands across servo ticks. (Until the wait was capped at T/4 a
    wait near T/2 plus the timer's lateness looked like a stalled executor and restarted
    the grid: 22 bad servo periods against 2 at 0.5 % late models.)"""
    totals = {}
    for early in (False, True):
        dropped = bad = 0
        for off_ms in np.arange(0.0, 33.0, 5.5):
            for seed in range(2):
                rng = np.random.default_rng(seed)
                arrivals = 0.3 + np.arange(450) * T + 0.0076 + rng.gamma(2.0, 1.2e-3, 450)
                late = rng.random(450) < 0.03
                arrivals[late] += rng.uniform(0.003, 0.020, late.sum())
                arrivals = np.sort(arrivals)
                ticks = 0.3 + off_ms * 1e-3 + np.arange(-9, 450) * T
                lock = PhaseLock(T, servo_guard_s=0.003, early=early)
                steps = _simulate(lock, arrivals, 14.0, t0=rng.uniform(0, T), servo=ticks,
                                  rng=rng, publish_s=0.003)  # fmt: skip
                n = arrivals[arrivals < steps[-1]]
                used = np.searchsorted(steps, n[:-1]) < np.searchsorted(steps, n[1:])
                dropped += int(np.sum(~used[180:]))
                per = _per_servo_period(steps, ticks[(ticks > 6.0) & (ticks < 14.0)], 0.0033)
                bad += int(np.sum(per != 1))
        totals[early] = (dropped, bad)
    assert totals[True][0] < 0.6 * totals[False][0], totals
    assert totals[True][1] <= totals[False][1], totals
