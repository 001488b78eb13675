"""Setup for qcbrl_tools (ament_python; also pip-installable in editable mode)."""

from setuptools import find_packages, setup

PACKAGE = "qcbrl_tools"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=[
        "qcbrl_bringup",
        "qcbrl_core",
        "qcbrl_perception",
        "qcbrl_reasoner",
        "qcbrl_ros",
        "qcbrl_sim",
        "qcbrl_sim_bridge",
        "gymnasium",
        "matplotlib",
        "mujoco",
        "numpy",
        "opencv-python-headless",
        "psutil",
        "PyYAML",
        "tqdm",
    ],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description=(
        "Tools: bags (record, play, inspect, replay), benchmarks, the HFO experiment, "
        "renders, perception tuning."
    ),
    license="Apache-2.0",
    # colcon test runs pytest for a package with a test dependency on it (docs/howto/testing.md).
    extras_require={"test": ["pytest"]},
    entry_points={
        "qcbrl.commands": [
            "bench.retrieval = qcbrl_tools.benches.retrieval:main",
            "bench.sim = qcbrl_tools.benches.sim:main",
            "bench.perception = qcbrl_tools.benches.perception:main",
            "bench.loop = qcbrl_tools.benches.loop:main",
            "bench.soak = qcbrl_tools.benches.soak:main",
            "bench.bag = qcbrl_tools.benches.bag:main",
            "bench.gym = qcbrl_tools.benches.gym:main",
            "calibrate.hfo = qcbrl_tools.experiments.calibrate:main",
            "bag.record = qcbrl_tools.bags.cli:record_main",
            "bag.play = qcbrl_tools.bags.cli:play_main",
            "bag.info = qcbrl_tools.bags.cli:info_main",
            "bag.replay = qcbrl_tools.bags.cli:replay_main",
            "experiment.hfo = qcbrl_tools.experiments.hfo:main",
            "perception.tune = qcbrl_tools.perception.tune:main",
            "render = qcbrl_tools.render:main",
            "render.scene = qcbrl_tools.render_scene:main",
            "topic.list = qcbrl_tools.ros_cli:topic_list_main",
            "topic.echo = qcbrl_tools.ros_cli:topic_echo_main",
            "topic.hz = qcbrl_tools.ros_cli:topic_hz_main",
            "node.list = qcbrl_tools.ros_cli:node_list_main",
            "param.get = qcbrl_tools.ros_cli:param_get_main",
            "param.set = qcbrl_tools.ros_cli:param_set_main",
        ],
    },
)
