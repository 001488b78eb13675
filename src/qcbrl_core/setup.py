"""Setup for qcbrl_core (ament_python; also pip-installable in editable mode)."""

from setuptools import find_packages, setup

PACKAGE = "qcbrl_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    # Default configuration as package data: found by qcbrl_core.config.data_file.
    package_data={PACKAGE: ["data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", ["qcbrl_core/data/qcbrl.yaml"]),
    ],
    python_requires=">=3.11",
    # What qcbrl_core imports (tests/core/test_packaging.py checks the list against the code);
    # exact versions for this repository are pinned in requirements/constraints.txt.
    install_requires=["numpy", "scipy", "PyYAML", "tqdm", "matplotlib"],
    extras_require={
        # qcbrl_core.gym: the Gymnasium environments (qcbrl/Gridworld-*, qcbrl/Lava-v0)
        "gym": ["gymnasium>=1.4"],
        # --backend ray of the experiments (qcbrl_core.experiments.ray_backend)
        "ray": ["ray>=2.60"],
        # colcon test runs pytest for a package with a test dependency on it
        # (docs/howto/testing.md).
        "test": ["pytest"],
    },
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description=(
        "Qualitative Case-Based Reasoning and Learning: EOPRA, CND, CBR cycle, RL, "
        "domains, experiments."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "qcbrl = qcbrl_core.cli:main",
        ],
        "qcbrl.commands": [
            "experiment.gridworld = qcbrl_core.experiments.grid:main_gridworld",
            "experiment.lava = qcbrl_core.experiments.grid:main_lava",
        ],
    },
)
