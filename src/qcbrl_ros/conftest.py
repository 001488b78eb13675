"""``colcon test`` runs pytest in this folder: collect this package's tests from tests/ instead."""

from colcon_packages import redirect

pytest_configure = redirect(__file__)
