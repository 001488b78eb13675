"""The type store of qcbrl's bags: ROS 2 Jazzy's message types plus qcbrl_interfaces (no rclpy).

The custom definitions are read from the installed interface package (``share/qcbrl_interfaces``
of the venv or of an ``AMENT_PREFIX_PATH`` entry, the ament index's prefixes), and registered
into the ``rosbags`` Jazzy type store, which computes their RIHS01 type hashes the way
rosidl_generator_type_description does; :func:`reference_hashes` reads the hashes the build
generated, so a test can hold the two equal.
"""

from __future__ import annotations

import json
import os
import sys
from functools import cache, lru_cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

INTERFACES_PACKAGE = "qcbrl_interfaces"


#: Earlier definitions of our types that bags were recorded with (``bags/README.md``): a message
#: recorded with one (its type hash says which) is read with it and lacks the fields added
#: since (readers use ``getattr`` with the default). EpisodeStatus before ``end_reason`` and
#: ``reason`` (issue 14), WorldState before the rules' facts:
LEGACY_DEFINITIONS: dict[str, tuple[str, ...]] = {
    f"{INTERFACES_PACKAGE}/msg/EpisodeStatus": (
        """uint8 STATE_IDLE=0
uint8 STATE_RUNNING=1
uint8 STATE_ENDED=2
uint8 OUTCOME_NONE=0
uint8 OUTCOME_GOAL=1
uint8 OUTCOME_CAPTURED_BY_DEFENSE=2
uint8 OUTCOME_OUT_OF_BOUNDS=3
uint8 OUTCOME_OUT_OF_TIME=4
std_msgs/Header header
uint32 episode_id
uint8 state                 # one of STATE_*
uint8 outcome               # one of OUTCOME_*; OUTCOME_NONE unless state is STATE_ENDED
bool near_miss              # the ball was kicked towards the goal but passed near a post or
uint32 decisions            # decision points so far in this episode
float32 duration            # episode time so far [s], simulation time
""",
    ),
    # WorldState before the rules' facts (``period_end`` ... ``ball_before``, issue 14):
    f"{INTERFACES_PACKAGE}/msg/WorldState": (
        """# Ground truth of the simulated world (field frame: origin at the centre spot,
# +x towards the attacked goal, +y to the left; SI units, radians).

std_msgs/Header header              # simulation time stamp; frame_id "field"
geometry_msgs/Pose ball             # ball pose [m]
geometry_msgs/Twist ball_velocity   # ball velocity [m/s, rad/s] in the field frame
RobotState[] robots
""",
    ),
}


class UnknownTypeError(LookupError):
    """A message type that is neither a Jazzy type nor one of qcbrl_interfaces."""


def interfaces_share_dir() -> Path:
    """The folder holding ``msg/*.msg`` of the installed qcbrl_interfaces (``make build``).

    Raises:
        FileNotFoundError: no folder with qcbrl_interfaces message definitions was found.
    """
    prefixes = [Path(sys.prefix)]
    prefixes += [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in prefixes:
        share = prefix / "share" / INTERFACES_PACKAGE
        if any((share / "msg").glob("*.msg")):
            return share
    raise FileNotFoundError(
        f"no {INTERFACES_PACKAGE} message definitions under {sys.prefix}/share or "
        "AMENT_PREFIX_PATH (build the interfaces: make build)"
    )


def custom_type_definitions(share_dir: Path | None = None) -> dict:
    """Parse the ``.msg`` files (and the services' ``.idl`` files, when built) of qcbrl_interfaces.

    Returns:
        The ``rosbags`` type dictionary (type name -> parse tree), ready for ``register``.
    """
    share = share_dir or interfaces_share_dir()
    types: dict = {}
    for path in sorted((share / "msg").glob("*.msg")):
        name = f"{INTERFACES_PACKAGE}/msg/{path.stem}"
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"), name))
    for path in sorted((share / "srv").glob("*.idl")):
        types.update(get_types_from_idl(path.read_text(encoding="utf-8")))
    return types


@lru_cache(maxsize=1)
def qcbrl_typestore() -> Typestore:
    """The Jazzy type store with qcbrl_interfaces registered (built once per process)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(custom_type_definitions())
    return store


@cache
def legacy_typestore(msgtype: str, digest: str) -> Typestore | None:
    """A type store in which ``msgtype`` has the earlier definition of type hash ``digest``
    (:data:`LEGACY_DEFINITIONS`), or None if no earlier definition has that hash."""
    for text in LEGACY_DEFINITIONS.get(msgtype, ()):
        types = dict(custom_type_definitions())
        types.update(get_types_from_msg(text, msgtype))
        store = get_typestore(Stores.ROS2_JAZZY)
        store.register(types)
        if store.hash_rihs01(msgtype) == digest:
            return store
    return None


@cache
def store_for(msgtype: str, digest: str) -> Typestore:
    """The type store to read a ``msgtype`` recorded with type hash ``digest``: the current one,
    or the one of the earlier definition with that hash (the current one if none has it).
    Cached: rosbags hashes a definition anew on every call (~0.1 ms), and a bag's messages
    repeat a few (type, hash) pairs."""
    store = qcbrl_typestore()
    if (
        digest.startswith("RIHS01_")
        and msgtype in store.fielddefs
        and digest != store.hash_rihs01(msgtype)
    ):
        return legacy_typestore(msgtype, digest) or store
    return store


def require_type(msgtype: str, store: Typestore | None = None) -> None:
    """Raise :class:`UnknownTypeError` unless ``msgtype`` is in the type store."""
    store = store or qcbrl_typestore()
    if msgtype not in store.fielddefs:
        raise UnknownTypeError(
            f"unknown message type {msgtype!r}: not a ROS 2 Jazzy type nor one of "
            f"{INTERFACES_PACKAGE}"
        )


def type_hash(msgtype: str, store: Typestore | None = None) -> str:
    """The RIHS01 type hash of ``msgtype`` (``RIHS01_<sha256 hex>``)."""
    store = store or qcbrl_typestore()
    require_type(msgtype, store)
    return store.hash_rihs01(msgtype)


def message_definition(msgtype: str, store: Typestore | None = None) -> str:
    """The concatenated ``.msg`` definition of ``msgtype`` and its dependencies (as in MCAP)."""
    store = store or qcbrl_typestore()
    require_type(msgtype, store)
    return store.generate_msgdef(msgtype, ros_version=2)[0]


def reference_hashes(share_dir: Path | None = None) -> dict[str, str]:
    """Type hashes from the build's type description files (``share/.../msg/*.json``).

    Empty when the interfaces were not built (the source tree has no ``.json`` files).
    """
    share = share_dir or interfaces_share_dir()
    hashes: dict[str, str] = {}
    for kind in ("msg", "srv"):
        for path in sorted((share / kind).glob("*.json")):
            for entry in json.loads(path.read_text(encoding="utf-8")).get("type_hashes", []):
                hashes[entry["type_name"]] = entry["hash_string"]
    return hashes
