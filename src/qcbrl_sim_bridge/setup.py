"""Setup for qcbrl_sim_bridge (ament_python; also pip-installable in editable mode)."""

from setuptools import find_packages, setup

PACKAGE = "qcbrl_sim_bridge"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    # Default configuration as package data: found by qcbrl_core.config.data_file.
    package_data={PACKAGE: ["data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", ["qcbrl_sim_bridge/data/sim_bridge.yaml"]),
    ],
    install_requires=[
        "qcbrl_core",
        "qcbrl_ros",
        "qcbrl_sim",
        "mujoco",
        "numpy",
    ],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description=(
        "MuJoCo humanoid-soccer world (fast and OP3 humanoid fidelities) and its ROS 2 bridge node."
    ),
    license="Apache-2.0",
    # colcon test runs pytest for a package with a test dependency on it (docs/howto/testing.md).
    extras_require={"test": ["pytest"]},
    entry_points={
        "console_scripts": [
            "sim_bridge_node = qcbrl_sim_bridge.sim_bridge_node:main",
        ],
    },
)
