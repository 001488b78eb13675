"""Setup for qcbrl_perception (ament_python; also pip-installable in editable mode)."""

from setuptools import find_packages, setup

PACKAGE = "qcbrl_perception"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    # Default configuration as package data: found by qcbrl_core.config.data_file.
    package_data={PACKAGE: ["data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", ["qcbrl_perception/data/perception.yaml"]),
    ],
    install_requires=[
        "qcbrl_core",
        "qcbrl_ros",
        "numpy",
        "opencv-python-headless",
    ],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description="Colour-based OpenCV perception for humanoid soccer and its ROS 2 node.",
    license="Apache-2.0",
    # colcon test runs pytest for a package with a test dependency on it (docs/howto/testing.md).
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "perception_node = qcbrl_perception.perception_node:main",
            "ground_truth_state = qcbrl_perception.ground_truth_node:main",
        ],
    },
)
