"""Workspace-wide pytest configuration."""

import os

import pytest

# Two cores: keep BLAS / OpenMP from oversubscribing when tests run solvers.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _corrupt_copy(bag, out, seed: int = 4):
    """A copy of the bag folder with 4 kB of noise at every 5 % of its MCAP from 25 to 75 %.

    One patch at 50 % can miss every compressed chunk (the 8 s synthetic_reach read in full
    with noise at 30, 40 or 50 %); eleven always hit one (the read stops after 56 of 240).
    """
    import random
    import shutil
    from pathlib import Path

    out = Path(out)
    shutil.copytree(bag, out)
    f = next(out.glob("*.mcap"))
    size, rng = f.stat().st_size, random.Random(seed)
    with open(f, "r+b") as fh:
        for k in range(5, 16):
            fh.seek(size * k // 20)
            fh.write(rng.randbytes(4096))
    return out


@pytest.fixture
def corrupt_copy():
    """``corrupt_copy(bag, out)``: a copy of a bag folder with noise mid-file (see above)."""
    return _corrupt_copy
