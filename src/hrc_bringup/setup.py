"""ament_python / pip install script for hrc_bringup."""

from pathlib import Path

from setuptools import find_namespace_packages, setup

package_name = "hrc_bringup"
BAGS = Path("..") / ".." / "bags"

setup(
    name=package_name,
    version="0.1.0",
    # Namespace packages: the data folders (no __init__.py) are packages too, so package_data
    # installs them without the "absent from packages" deprecation of setuptools.
    packages=find_namespace_packages(include=[package_name, package_name + ".*"]),
    package_data={package_name: ["py.typed", "**/*.yaml", "**/*.json", "**/*.xml", "**/*.urdf"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # ros2 launch files and ROS-format parameter files (generated from graphs/), and the
        # perception configs they name.
        (
            f"share/{package_name}/launch",
            sorted(str(f) for f in Path("launch").glob("*.launch.py")),
        ),
        (
            f"share/{package_name}/config",
            sorted(
                [str(f) for f in Path("config").glob("*.yaml")]
                + [
                    str(f)
                    for f in Path(package_name, "config").iterdir()
                    if f.suffix in (".yaml", ".xml")
                ]
            ),
        ),
        # Looking at a run: RViz config and Foxglove layout.
        (f"share/{package_name}/rviz", ["rviz/hrc.rviz"]),
        (f"share/{package_name}/foxglove", ["foxglove/hrc_layout.json"]),
        # The demo bag (hrc demo's default), from the repository's bags/ (built in-tree).
        *[
            (f"share/{package_name}/bags/{b}", sorted(str(f) for f in (BAGS / b).iterdir()))
            for b in ("synthetic_reach",)
        ],
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hrc developers",
    maintainer_email="hrc@example.org",
    description="The hrc command-line tool and launcher.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": ["hrc = hrc_bringup.cli:main"],
    },
)
