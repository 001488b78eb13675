"""Setup for qcbrl_bringup (ament_python; also pip-installable in editable mode)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "qcbrl_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    # Default configuration as package data: found by qcbrl_core.config.data_file.
    package_data={PACKAGE: ["data/fastdds/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config/fastdds", ["qcbrl_bringup/data/fastdds/localhost_udp.xml"]),
        # The launch files (each node package installs its own parameters file to
        # share/<package>/config).
        ("share/" + PACKAGE + "/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=[
        "qcbrl_core",
        "qcbrl_perception",
        "qcbrl_reasoner",
        "qcbrl_referee",
        "qcbrl_ros",
        "qcbrl_sim_bridge",
        "foxglove-sdk",
        "matplotlib",
        "numpy",
        "opencv-python-headless",
        "PyYAML",
        "tqdm",
        "websockets",
    ],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description=(
        "Bringup: `qcbrl system` (the four nodes in one process or four), launch files "
        "and the nodes' parameter files."
    ),
    license="Apache-2.0",
    # colcon test runs pytest for a package with a test dependency on it (docs/howto/testing.md).
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "live_view_node = qcbrl_bringup.live_view:main",
        ],
        "qcbrl.commands": [
            "system = qcbrl_bringup.system:main",
            "report = qcbrl_bringup.report:main",
        ],
    },
)
