"""ament_python / pip install script for hrc_avoidance."""

from setuptools import find_namespace_packages, setup

package_name = "hrc_avoidance"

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
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hrc developers",
    maintainer_email="hrc@example.org",
    description="CLIKFR and NMPC collision avoidance.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": [
            "avoidance_node = hrc_avoidance.ros.avoidance_node:main",
            "arm_adapter = hrc_avoidance.ros.arm_adapter:main",
        ],
    },
)
