"""Setup for qcbrl_ros (ament_python; also pip-installable in editable mode)."""

from setuptools import find_packages, setup

PACKAGE = "qcbrl_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["qcbrl_core", "PyYAML", "mcap", "rosbags", "numpy", "opencv-python-headless"],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description=(
        "The shared ROS 2 layer: parameter schema, QoS profiles, topic and service names, "
        "node entry point, rosbag2 files with the project typestore."
    ),
    license="Apache-2.0",
    # colcon test runs pytest for a package with a test dependency on it (docs/howto/testing.md).
    extras_require={"test": ["pytest"]},
)
