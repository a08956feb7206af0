"""ament_python / pip install script for hrc_bringup."""

from setuptools import find_packages, setup

package_name = "hrc_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={
        package_name: ["py.typed", "**/*.yaml", "**/*.json", "**/*.xml", "**/*.urdf", "**/*.npz"]
    },
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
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
