"""Setup for qcbrl_referee (ament_python; also pip-installable in editable mode)."""

from setuptools import find_packages, setup

PACKAGE = "qcbrl_referee"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    # Default configuration as package data: found by qcbrl_core.config.data_file.
    package_data={PACKAGE: ["data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", ["qcbrl_referee/data/referee.yaml"]),
    ],
    install_requires=[
        "qcbrl_core",
        "qcbrl_ros",
        "numpy",
    ],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description="ROS 2 referee node: runs episodes and judges their outcome.",
    license="Apache-2.0",
    # colcon test runs pytest for a package with a test dependency on it (docs/howto/testing.md).
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "referee_node = qcbrl_referee.referee_node:main",
        ],
        "qcbrl.commands": [],
    },
)
