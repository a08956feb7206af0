"""The workspace layout and package metadata stay what colcon and pip both expect."""

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = [
    "hrc_kinematics",
    "src/hrc_ros",
    "hrc_avoidance",
    "hrc_perception",
    "hrc_sim",
    "src/hrc_bringup",
]


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_package_is_ament_python_with_matching_name(pkg):
    root = ET.parse(ROOT / pkg / "package.xml").getroot()
    name = root.findtext("name")
    assert root.get("format") == "3"
    assert name == Path(pkg).name
    assert root.find("export/build_type").text == "ament_python"
    assert (ROOT / pkg / "resource" / name).is_file()
    assert (ROOT / pkg / name / "__init__.py").is_file()
    assert f'package_name = "{name}"' in (ROOT / pkg / "setup.py").read_text()


def test_hrc_cli_lists_its_subcommands():
    from hrc_bringup.cli import build_parser

    help_text = build_parser().format_help()
    assert "COMMAND" in help_text
