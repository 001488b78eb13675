"""Setup for qcbrl_bringup (ament_python; also pip-installable in editable mode)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "qcbrl_bringup"
# The nodes' parameters files live in the repository's config/ (qcbrl_bringup.nodes.CONFIG_DIR);
# installed next to the launch files, where the launch files look for them.
CONFIG = sorted(glob("../../config/*.yaml"))

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/launch", sorted(glob("launch/*.launch.py"))),
        ("share/" + PACKAGE + "/config", CONFIG),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="qcbrl developers",
    maintainer_email="qcbrl@example.org",
    description=(
        "Bringup: `qcbrl system` (the four nodes in one process or four), launch files "
        "and the nodes' parameter files."
    ),
    license="Apache-2.0",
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
