"""Shared fixtures of the perception tests: the real captures and the synthetic D415."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # perception_helpers (importlib mode)

from perception_helpers import DATA, TUM_K


@pytest.fixture(scope="session")
def five_people():
    from hrc_perception.files import read_pcd

    return read_pcd(DATA / "pcl_five_people.pcd")


@pytest.fixture(scope="session")
def tum_desk():
    from hrc_perception.files import read_rgbd_pngs

    return read_rgbd_pngs(DATA / "open3d_TUM_depth.png", DATA / "open3d_TUM_color.png", TUM_K)


@pytest.fixture(scope="session")
def person_boxes():
    people = json.loads((DATA / "five_people_person_boxes.json").read_text())["people"]
    return np.array([p["min"] for p in people]), np.array([p["max"] for p in people])
