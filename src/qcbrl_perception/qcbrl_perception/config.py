"""Perception parameters: one schema for the YAML file, the ROS node and the pipeline.

Every parameter is declared once in :data:`PARAMETERS` (name, default, description, range); the
node turns them into ``ParameterDescriptor`` s, :func:`load_config` reads the same names from
``qcbrl_perception/data/perception.yaml`` (the node's ``--params-file``, ROS format), and
:func:`config_from_values` builds the typed :class:`PerceptionConfig` the pipeline takes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from qcbrl_core.config import data_file
from qcbrl_perception.geometry import CameraMount
from qcbrl_ros import names
from qcbrl_ros.params import Param, ParamError, ParamsFileError, Schema, flatten, read_params_file

NODE_NAME = "perception_node"

#: Colour classes segmented by the pipeline, in the order they are processed.
COLOUR_CLASSES = ("ball", "goalpost", "defender", "goalkeeper", "attacker")


class ConfigError(ValueError):
    """A perception parameter file or value that cannot be used (the message says why)."""


def _hsv(cls: str, h: tuple[int, int], s: tuple[int, int], v: tuple[int, int]) -> list[Param]:
    what = f"{cls} colour range (OpenCV HSV: H 0-179, S and V 0-255)"
    wrap = "; h_min > h_max wraps through 0 (for red)"
    return [
        Param(f"{cls}.h_min", h[0], f"{what}: lowest hue{wrap}", 0, 179),
        Param(f"{cls}.h_max", h[1], f"{what}: highest hue", 0, 179),
        Param(f"{cls}.s_min", s[0], f"{what}: lowest saturation", 0, 255),
        Param(f"{cls}.s_max", s[1], f"{what}: highest saturation", 0, 255),
        Param(f"{cls}.v_min", v[0], f"{what}: lowest value", 0, 255),
        Param(f"{cls}.v_max", v[1], f"{what}: highest value", 0, 255),
    ]


PARAMETERS: tuple[Param, ...] = (
    Param("camera.height", 0.45, "optical centre above the ground [m]", 0.05, 3.0),
    Param("camera.pitch", 0.4363, "downward tilt of the optical axis [rad]", -0.5, 1.5),
    Param("camera.yaw", 0.0, "pan of the optical axis, CCW from the front [rad]", -3.1416, 3.1416),
    Param("camera.offset_x", 0.0, "optical centre ahead of the robot origin [m]", -0.5, 0.5),
    Param("morphology.open_kernel", 3, "opening kernel size [px] on every mask (<2 off)", 0, 15),
    Param(
        "colour.constancy",
        True,
        "scale the channels so that the field looks its reference colour (white balance and "
        "exposure from the field's green)",
    ),
    Param("colour.field_r", 36.0, "the field's reference colour: red (0-255)", 1.0, 255.0),
    Param("colour.field_g", 119.0, "the field's reference colour: green (0-255)", 1.0, 255.0),
    Param("colour.field_b", 36.0, "the field's reference colour: blue (0-255)", 1.0, 255.0),
    Param("colour.max_gain", 2.0, "largest channel gain of the correction", 1.0, 8.0),
    Param(
        "denoise.sigma",
        2.5,
        "estimated sensor noise [grey levels] above which a frame is smoothed (0: always)",
        0.0,
        255.0,
    ),
    *_hsv("ball", (6, 25), (120, 255), (30, 255)),
    Param("ball.enabled", True, "detect the ball"),
    Param("ball.radius", 0.07, "ball radius [m]", 0.01, 0.5),
    Param("ball.min_area", 6, "smallest ball blob [px]", 1, 100000),
    Param("ball.min_fill", 0.5, "smallest blob area / bounding box area for a ball", 0.0, 1.0),
    Param("ball.max_aspect", 1.8, "largest bounding box elongation for a ball", 1.0, 10.0),
    Param(
        "ball.max_size_error",
        0.4,
        "largest relative difference of a ball candidate's distances from its apparent size and "
        "from its ground-plane projection",
        0.01,
        10.0,
    ),
    Param(
        "ball.max_roundness",
        0.2,
        "largest RMS distance of a ball candidate's edge from its fitted silhouette, relative to "
        "its radius",
        0.01,
        1.0,
    ),
    Param(
        "ball.min_arc",
        0.15,
        "least share of its circumference a ball candidate's uncut edge must span",
        0.05,
        1.0,
    ),
    Param("ball.min_confidence", 0.25, "least confidence of a reported ball", 0.0, 1.0),
    *_hsv("goalpost", (20, 42), (60, 255), (50, 255)),
    Param("goalpost.enabled", True, "detect the goalposts"),
    Param("goalpost.radius", 0.05, "goalpost radius [m]", 0.005, 0.5),
    Param("goalpost.min_area", 15, "smallest goalpost blob [px]", 1, 100000),
    Param(
        "goalpost.min_elongation",
        1.5,
        "smallest height / width of a goalpost blob not cut by the image border",
        0.0,
        100.0,
    ),
    Param(
        "goalpost.min_size_px",
        12,
        "narrowest post [px] placed by its width when its foot is below the image",
        1,
        1000,
    ),
    Param(
        "goalpost.max_distance",
        8.0,
        "farthest a goalpost can be from a robot in the attacked half [m]",
        0.5,
        100.0,
    ),
    Param("goalpost.goal_width", 2.7, "distance between the posts' centres [m]", 0.1, 20.0),
    Param(
        "goalpost.width_tolerance",
        0.35,
        "relative tolerance on the seen post spacing before sides are called unknown",
        0.0,
        10.0,
    ),
    *_hsv("defender", (140, 160), (120, 255), (20, 255)),
    Param("defender.enabled", True, "detect defenders"),
    *_hsv("goalkeeper", (170, 5), (120, 255), (40, 255)),
    Param("goalkeeper.enabled", True, "detect goalkeepers"),
    *_hsv("attacker", (0, 179), (0, 40), (200, 255)),
    Param("attacker.enabled", False, "detect (white) attackers; off: field lines are white"),
    Param("robot.radius", 0.08, "robot centre behind its nearest seen edge [m]", 0.0, 1.0),
    Param("robot.half_width", 0.13, "half the width of a robot [m]", 0.01, 1.0),
    Param(
        "robot.foot_height",
        0.03,
        "height of a robot's lowest coloured pixel above the ground (grey soles) [m]",
        0.0,
        0.5,
    ),
    Param("robot.height", 0.51, "height of a robot [m] (size cross-check)", 0.05, 3.0),
    Param("robot.min_area", 40, "smallest robot blob [px]", 1, 100000),
    Param("robot.close_kernel", 5, "closing kernel [px] joining a robot's parts", 0, 31),
    Param(
        "robot.sole_s_max",
        60,
        "soles under a robot's lowest coloured pixel: highest saturation (OpenCV HSV)",
        0,
        255,
    ),
    Param(
        "robot.sole_v_max",
        120,
        "soles under a robot's lowest coloured pixel: highest value; 0 turns the check off",
        0,
        255,
    ),
    Param(
        "confidence.size_tolerance",
        0.25,
        "relative disagreement of ground and size distances that halves the confidence",
        0.01,
        10.0,
    ),
    Param("node.frame_buffer", 30, "camera frames kept to pair with decisions", 1, 1000),
    Param(
        "node.decision_timeout",
        2.0,
        "seconds a decision waits for its frame before a not-visible state is sent",
        0.01,
        60.0,
    ),
    Param("node.warn_period", 5.0, "least seconds between two warnings of a kind", 0.0, 3600.0),
    Param("node.output_frame_id", "base_footprint", "frame_id of detections and states"),
    Param("node.decision_topic", names.DECISION_POINT, "topic of the sim bridge's decision points"),
)

#: The node's schema (qcbrl_ros.params): descriptors, start-up and set_parameters checks.
SCHEMA = Schema(NODE_NAME, PARAMETERS)


@dataclass(frozen=True)
class HsvRange:
    """A box in OpenCV HSV space; ``h_min > h_max`` wraps through hue 0."""

    h_min: int
    h_max: int
    s_min: int
    s_max: int
    v_min: int
    v_max: int

    @property
    def wraps(self) -> bool:
        """True when the hue range passes through 0 (red)."""
        return self.h_min > self.h_max


@dataclass(frozen=True)
class ColourClass:
    """A colour class: its name, whether it is detected, and its HSV range."""

    name: str
    enabled: bool
    hsv: HsvRange


@dataclass(frozen=True)
class BallConfig:
    """Ball shape, blob filter and the candidates' geometric checks."""

    radius: float
    min_area: int
    min_fill: float
    max_aspect: float
    max_size_error: float = 0.4
    max_roundness: float = 0.2
    min_arc: float = 0.15
    min_confidence: float = 0.25


@dataclass(frozen=True)
class ColourConfig:
    """Colour constancy and denoising of the frame before segmentation."""

    constancy: bool = True
    field_rgb: tuple[float, float, float] = (36.0, 119.0, 36.0)
    max_gain: float = 2.0
    denoise_sigma: float = 2.5


@dataclass(frozen=True)
class GoalpostConfig:
    """Goalpost shape, blob filter and the goal's width."""

    radius: float
    min_area: int
    min_elongation: float
    min_size_px: int
    max_distance: float
    goal_width: float
    width_tolerance: float


@dataclass(frozen=True)
class RobotConfig:
    """Robot shape and blob filter."""

    radius: float
    half_width: float
    foot_height: float
    height: float
    min_area: int
    close_kernel: int
    sole_s_max: int = 60
    sole_v_max: int = 120


@dataclass(frozen=True)
class NodeConfig:
    """Settings of perception_node only."""

    frame_buffer: int
    decision_timeout: float
    warn_period: float
    output_frame_id: str
    decision_topic: str


@dataclass(frozen=True)
class PerceptionConfig:
    """Everything the perception pipeline and node are configured with."""

    mount: CameraMount
    open_kernel: int
    colours: dict[str, ColourClass]
    ball: BallConfig
    goalpost: GoalpostConfig
    robot: RobotConfig
    size_tolerance: float
    node: NodeConfig
    colour: ColourConfig = ColourConfig()


def defaults() -> dict[str, bool | int | float | str]:
    """The default value of every parameter, by dotted name."""
    return {p.name: p.default for p in PARAMETERS}


def check_value(name: str, value: object) -> bool | int | float | str:
    """Validate one parameter value against its spec and return it in the spec's type.

    Raises:
        ConfigError: unknown name, wrong type, non-finite or out-of-range value.
    """
    try:
        return SCHEMA.check(name, value)
    except ParamError as exc:
        raise ConfigError(str(exc)) from None


def config_from_values(values: Mapping[str, object] | None = None) -> PerceptionConfig:
    """Build a :class:`PerceptionConfig` from dotted-name values (missing names: defaults).

    >>> config_from_values({"ball.radius": 0.1}).ball.radius
    0.1

    Raises:
        ConfigError: see :func:`check_value`.
    """
    merged = defaults()
    for name, value in (values or {}).items():
        merged[name] = check_value(name, value)
    v = merged
    colours = {
        c: ColourClass(
            name=c,
            enabled=bool(v[f"{c}.enabled"]),
            hsv=HsvRange(
                *(
                    int(v[f"{c}.{k}"])
                    for k in ("h_min", "h_max", "s_min", "s_max", "v_min", "v_max")
                )
            ),
        )
        for c in COLOUR_CLASSES
    }
    for c in colours.values():
        if c.hsv.s_min > c.hsv.s_max or c.hsv.v_min > c.hsv.v_max:
            raise ConfigError(f"{c.name}: s_min/v_min must not exceed s_max/v_max")
    return PerceptionConfig(
        mount=CameraMount(
            height=float(v["camera.height"]),
            pitch=float(v["camera.pitch"]),
            yaw=float(v["camera.yaw"]),
            offset_x=float(v["camera.offset_x"]),
        ),
        open_kernel=int(v["morphology.open_kernel"]),
        colours=colours,
        ball=BallConfig(
            radius=float(v["ball.radius"]),
            min_area=int(v["ball.min_area"]),
            min_fill=float(v["ball.min_fill"]),
            max_aspect=float(v["ball.max_aspect"]),
            max_size_error=float(v["ball.max_size_error"]),
            max_roundness=float(v["ball.max_roundness"]),
            min_arc=float(v["ball.min_arc"]),
            min_confidence=float(v["ball.min_confidence"]),
        ),
        goalpost=GoalpostConfig(
            radius=float(v["goalpost.radius"]),
            min_area=int(v["goalpost.min_area"]),
            min_elongation=float(v["goalpost.min_elongation"]),
            min_size_px=int(v["goalpost.min_size_px"]),
            max_distance=float(v["goalpost.max_distance"]),
            goal_width=float(v["goalpost.goal_width"]),
            width_tolerance=float(v["goalpost.width_tolerance"]),
        ),
        robot=RobotConfig(
            radius=float(v["robot.radius"]),
            half_width=float(v["robot.half_width"]),
            foot_height=float(v["robot.foot_height"]),
            height=float(v["robot.height"]),
            min_area=int(v["robot.min_area"]),
            close_kernel=int(v["robot.close_kernel"]),
            sole_s_max=int(v["robot.sole_s_max"]),
            sole_v_max=int(v["robot.sole_v_max"]),
        ),
        size_tolerance=float(v["confidence.size_tolerance"]),
        node=NodeConfig(
            frame_buffer=int(v["node.frame_buffer"]),
            decision_timeout=float(v["node.decision_timeout"]),
            warn_period=float(v["node.warn_period"]),
            output_frame_id=str(v["node.output_frame_id"]),
            decision_topic=str(v["node.decision_topic"]),
        ),
        colour=ColourConfig(
            constancy=bool(v["colour.constancy"]),
            field_rgb=(
                float(v["colour.field_r"]),
                float(v["colour.field_g"]),
                float(v["colour.field_b"]),
            ),
            max_gain=float(v["colour.max_gain"]),
            denoise_sigma=float(v["denoise.sigma"]),
        ),
    )


def read_parameter_file(path: str | Path, node_name: str = NODE_NAME) -> dict[str, object]:
    """Read the dotted-name values for ``node_name`` from a ROS 2 parameter YAML file.

    The file has the ``--params-file`` layout: ``<node or /**>: ros__parameters: {...}``,
    nested mappings joined with dots (:func:`qcbrl_ros.params.read_params_file`).

    Raises:
        ConfigError: unreadable file, bad YAML, or no ``ros__parameters`` for the node.
    """
    try:
        sections = read_params_file(path)
    except ParamsFileError as exc:
        raise ConfigError(f"perception parameters: {exc}") from None
    keys = [k for k in ("/**", node_name, "/" + node_name) if k in sections]
    if not keys:
        raise ConfigError(f"{path}: no '{node_name}:' or '/**:' section with ros__parameters")
    values: dict[str, object] = {}
    for key in keys:
        values.update(flatten(sections[key]))
    return values


def load_config(path: str | Path | None = None) -> PerceptionConfig:
    """Load ``qcbrl_perception/data/perception.yaml`` (or ``path``) into a
    :class:`PerceptionConfig`.

    ``None`` uses the repository's file if it is found, else the defaults. Unknown names in
    the file are errors (a typo would otherwise be ignored silently).
    """
    if path is None:
        path = default_config_path()
        if path is None:
            return config_from_values()
    return config_from_values(read_parameter_file(path))


def default_config_path() -> Path | None:
    """This package's ``data/perception.yaml`` (package data), if present."""
    path = data_file("qcbrl_perception", "perception.yaml")
    return path if path.is_file() else None
