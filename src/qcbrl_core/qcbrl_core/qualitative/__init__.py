"""Qualitative spatial representation: EOPRA discretisation and CNDs."""

from .cnd import Cnd, distance_cnd, full_cnd, make_cnd, orientation_cnd
from .eopra import (
    DEFAULT_EOPRA,
    DISTANCE_NAMES,
    ORIENTATION_NAMES,
    EopraConfig,
    discretise_distance,
    discretise_distances,
    discretise_orientation,
    discretise_orientations,
    distance_ring,
    relation_index,
    relation_indices,
    relation_name,
    relation_parts,
    relation_region,
)

__all__ = [
    "DEFAULT_EOPRA",
    "DISTANCE_NAMES",
    "ORIENTATION_NAMES",
    "Cnd",
    "EopraConfig",
    "discretise_distance",
    "discretise_distances",
    "discretise_orientation",
    "discretise_orientations",
    "distance_cnd",
    "distance_ring",
    "full_cnd",
    "make_cnd",
    "orientation_cnd",
    "relation_index",
    "relation_indices",
    "relation_name",
    "relation_parts",
    "relation_region",
]
