"""Shared fixtures for hrc_kinematics tests (no /work/shared needed: data ships in the package)."""

from importlib import resources

import numpy as np
import pytest

from hrc_kinematics import load_robot

MODELS = ["elfin5", "elfin5_thesis", "planar3"]


@pytest.fixture(scope="session")
def robots():
    return {name: load_robot(name) for name in MODELS}


@pytest.fixture(scope="session")
def elfin5_urdf_path():
    return resources.files("hrc_kinematics.models") / "elfin5.urdf"


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
