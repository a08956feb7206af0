"""Seeded crossing regression set: collision-free and goal reached (test/data/crossings/README.md)."""

from pathlib import Path

import pytest
from hrc_sim.runner import between_samples_min_distance, run_scenario
from hrc_sim.scenarios import load_scenario

DATA = Path(__file__).resolve().parents[1] / "data" / "crossings"
FILES = sorted(DATA.glob("crossing_*.yaml"))
_N = "005 006 008 011 s41_063 s42_010 s43_001 s41_078 s41_079 s1920_092"
NMPC = tuple(_N.split())


def _check(path: Path, controller: str) -> None:
    run = run_scenario(load_scenario(path), controller)
    m = run.metrics
    assert m.limit_violations == 0, path.name
    assert between_samples_min_distance(run, substeps=4) >= 0.0, path.name
    assert m.reached, (path.name, m.position_error_m)


def test_the_set_is_there():
    assert len(FILES) >= 10


#: Known failures, visible (strict: a pass is reported). None since the looked-ahead sphere
#: rows (CLIKFRParams.lookahead_s): s1_009, CLIKFR's saturated dodge of a 1.19 m/s head-size
#: sphere (−6 mm with the elbow capsule's rows), now steps out of the sphere's path.
#: None since the predictive guard (hrc_avoidance.guard): s42_010, a 1.58 m/s sphere after a
#: 0.47 m/s one, CLIKFR −113 mm without it.
CLIKFR_XFAIL: dict[str, str] = {}


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(f, marks=pytest.mark.xfail(strict=True, reason=CLIKFR_XFAIL[f.stem]))
        if f.stem in CLIKFR_XFAIL
        else f
        for f in FILES
    ],
    ids=lambda p: p.stem,
)
def test_clikfr_clears_and_reaches(path):
    _check(path, "clikfr")


@pytest.mark.parametrize("path", [f for f in FILES if f.stem.endswith(NMPC)], ids=lambda p: p.stem)
def test_nmpc_clears_and_reaches(path):
    _check(path, "nmpc")


# crossing_s42_010 was the second file here: since the coarse steps (NmpcParams.coarse_steps)
# the NMPC clears it without the tail's nearest-approach point as well
@pytest.mark.parametrize("name", ["crossing_s41_063"])
def test_nmpc_without_the_tail_lookahead_is_hit(name):
    """The tail's nearest-approach point is what clears this (the test can fail; the NMPC
    alone, without the predictive guard)."""
    import dataclasses

    scn = load_scenario(DATA / f"{name}.yaml")
    off = dataclasses.replace(
        scn, controllers={**scn.controllers, "nmpc": {"tail_lookahead_s": 0, "guard": False}}
    )
    assert between_samples_min_distance(run_scenario(off, "nmpc"), substeps=4) < 0.0


def test_nmpc_with_the_squared_rows_on_the_uniform_horizon_is_hit():
    """Distance rows + coarse steps are what clear this one (the test can fail)."""
    import dataclasses

    scn = load_scenario(DATA / "crossing_s41_078.yaml")
    old = {"sphere_row": "squared", "coarse_steps": 0, "guard": False}
    off = dataclasses.replace(scn, controllers={**scn.controllers, "nmpc": old})
    assert between_samples_min_distance(run_scenario(off, "nmpc"), substeps=4) < 0.0


def test_recovery_is_what_reaches_the_stalled_goal():
    """Without the recovery the stall case parks with a joint at its limit (the test can fail)."""
    scn = load_scenario(DATA / "crossing_s1_008.yaml")
    import dataclasses

    off = dataclasses.replace(scn, controllers={**scn.controllers, "clikfr": {"recovery": False}})
    assert not run_scenario(off, "clikfr").metrics.reached
