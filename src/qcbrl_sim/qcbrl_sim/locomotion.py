"""OP3 locomotion: standing pose, a velocity-tracking walking gait, a kick, fall detection.

Pure numpy (no MuJoCo import): a :class:`Op3Controller` turns a planar command
``(vx, vy, wz)`` in the robot frame and the torso orientation into the 20 position targets of the
OP3's actuators, once per control period.

Gait: a periodic open-loop pattern in *foot space* (sine lateral sway of the hips over the stance
foot, a sine leg lift of the swing foot, a linear stride whose length is the commanded velocity
divided by the step frequency, hip yaw for turning), converted to joint angles by the leg's
analytic inverse kinematics (two-link sagittal chain + hip roll, foot kept parallel to the torso),
plus a proportional-derivative feedback of torso pitch and roll onto the ankles and hips.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, fields

import numpy as np

from qcbrl_core.domains.soccer.params import hfo_params_from_dict
from qcbrl_sim.humanoid_skills import SoccerSkillParams
from qcbrl_sim.op3_model import JOINTS, N_JOINTS

THIGH = 0.11015  # hip-pitch to knee axis, m (op3 MJCF)
SHANK = 0.11  # knee to ankle-pitch axis, m
_J = {name: i for i, name in enumerate(JOINTS)}
# Actuator sign of each leg joint relative to a "physical" convention shared by both legs:
# pitch angles about +y (positive = toes/leg backwards), roll about +x, yaw about +z.
_LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ank_pitch", "ank_roll")
_LEG_SIGNS = {"l": (-1.0, -1.0, 1.0, 1.0, -1.0, 1.0), "r": (-1.0, -1.0, -1.0, -1.0, 1.0, 1.0)}


@dataclass(frozen=True)
class GaitParams:
    """Walking-gait parameters (qcbrl_sim/data/humanoid.yaml ``gait``).

    Attributes:
        frequency_hz: gait cycles (two steps) per second.
        hip_height: hip axis over the ankle axis while walking, m.
        foot_x: ankle position ahead of the hip at rest, m.
        foot_y: extra outward foot offset at rest, m.
        torso_lean: forward lean of the torso (hip pitch bias), rad.
        sway: lateral hip shift over the stance foot, m.
        sway_phase: phase lead of the sway, fraction of a cycle.
        step_height: swing-foot lift, m.
        stride_gain: stride length per commanded velocity (1 = kinematic, >1 compensates slip).
        max_vx, max_vy, max_wz: command limits, m/s and rad/s (``max_vx`` forwards).
        max_back_vx: backwards speed limit, m/s.
        pitch_kp, pitch_kd: torso-pitch feedback to the ankle pitch, rad/rad, rad/(rad/s).
        roll_kp, roll_kd: torso-roll feedback to the hip roll, rad/rad, rad/(rad/s).
        arm_swing: shoulder pitch swing per stride length, rad/m.
        head_tilt: head tilt while walking (negative looks down), rad.
        ramp_s: time to blend from standing into the gait and back, s.
        max_head_pan: largest head pan a look may ask for, rad (the OP3's pan servo turns
            further; beyond this the torso should turn instead).
    """

    frequency_hz: float = 2.5
    hip_height: float = 0.175
    foot_x: float = 0.0
    foot_y: float = 0.0
    torso_lean: float = 0.05
    sway: float = 0.02
    sway_phase: float = 0.0
    step_height: float = 0.03
    stride_gain: float = 1.0
    max_vx: float = 0.2
    max_back_vx: float = 0.1
    max_vy: float = 0.08
    max_wz: float = 0.8
    pitch_kp: float = 0.0
    pitch_kd: float = 0.0
    roll_kp: float = 0.0
    roll_kd: float = 0.0
    arm_swing: float = 4.0
    head_tilt: float = -0.5
    ramp_s: float = 0.4
    max_head_pan: float = 1.2


@dataclass(frozen=True)
class KickParams:
    """Kick parameters (qcbrl_sim/data/humanoid.yaml ``kick``); times in s, angles in rad, lengths
    in m.

    The kick shifts the weight over the support leg while lifting the kicking foot, draws it back,
    swings it forward through the ball and returns. A ball counts as kickable ``0 < x <= reach_m``
    ahead and ``|y| <= max_lateral`` aside (the foot on the ball's side kicks). ``full_power``
    (m/s) is the requested power of a full-speed swing; lower powers slow the swing down to
    ``min_strength``.
    """

    shift_s: float = 0.7
    windup_s: float = 0.38
    swing_s: float = 0.145
    recover_s: float = 0.42
    shift_y: float = 0.053
    lift: float = 0.037
    back_x: float = -0.05
    forward_x: float = 0.125
    reach_m: float = 0.22
    max_lateral: float = 0.11
    full_power: float = 1.0
    min_strength: float = 0.4


@dataclass(frozen=True)
class FallParams:
    """Fall detection, get-up and the incapable-player rule (qcbrl_sim/data/humanoid.yaml ``fall``).

    Attributes:
        min_up_z: the torso counts as fallen when its up axis' world z falls below this.
        min_height: ...or when the torso origin is lower than this, m.
        settle_s: a fallen robot lies still (servos holding the standing pose) this long before
            it starts a get-up, s.
        getup_up_z: a get-up succeeded when, at its end, the up axis' world z is above this...
        getup_height: ...and the torso origin is higher than this, m.
        getup_attempts: get-ups a robot may try before the referee's incapable-player rule.
        penalty_s: the incapable player stays off the field this long, then re-enters on the
            touchline (RoboCup Humanoid rules: removal penalty, 30 s), s.
    """

    min_up_z: float = 0.5
    min_height: float = 0.16
    settle_s: float = 0.5
    getup_up_z: float = 0.9
    getup_height: float = 0.2
    getup_attempts: float = 3.0
    penalty_s: float = 30.0


@dataclass(frozen=True)
class Keyframe:
    """A get-up key pose in a symmetric physical convention, reached in ``duration`` s with a
    cubic ease from the previous one.

    Attributes:
        duration: s.
        arm: shoulder pitch, rad (positive swings the arms forwards, pi/2 points them ahead).
        arm_roll: shoulder roll, rad (pi/2: the arm in the sagittal plane; 0.8 hangs beside).
        elbow: elbow, rad.
        hip: hip pitch, rad (negative flexes the thigh forwards).
        knee: knee, rad (positive bends).
        lean: foot pitch relative to flat under the shank, rad (``leg_ik``'s torso lean: the
            ankle is ``-(hip + knee) - lean``).
    """

    duration: float
    arm: float
    arm_roll: float
    elbow: float
    hip: float
    knee: float
    lean: float


_OVERHEAD = -1.57  # arm roll: the arms point past the head (swept there flat along the ground)
_SQUAT = Keyframe(0.6, 0.8, 1.2, 0.3, -1.6, 2.4, 0.3)  # on the feet, knees deep, arms forward

#: Get-up from lying on the front (face down): sweep the arms flat along the ground past the
#: head, push the shoulders up on them, pull the knees under the hips (feet flat), push the
#: torso back over the feet with the arms, squat. Then :data:`GETUP_HOLD_S` in the squat and
#: :data:`GETUP_RISE_S` into the standing pose. Found by a grid over the push and fold
#: poses in MuJoCo (docs/design/humanoid.md "Falls and getting up").
GETUP_FRONT: tuple[Keyframe, ...] = (
    Keyframe(0.5, 0.0, _OVERHEAD, 0.0, -0.2, 0.2, 0.0),
    Keyframe(0.6, -1.2, _OVERHEAD, 0.0, -0.6, 0.6, 0.0),
    Keyframe(0.6, -2.3, _OVERHEAD, 0.0, -2.2, 2.7, -0.5),
    Keyframe(0.6, -2.6, _OVERHEAD, 0.0, -2.4, 2.8, 0.6),
    _SQUAT,
)
#: Get-up from the back: arms past the head, push the shoulders up on the hands behind the
#: back (sit up), fold the legs with the feet flat by the hips, push the torso forwards over
#: the feet with the arms while the hips flex, squat.
GETUP_BACK: tuple[Keyframe, ...] = (
    Keyframe(0.5, 0.0, _OVERHEAD, 0.0, -0.2, 0.2, 0.0),
    Keyframe(0.6, 1.3, _OVERHEAD, 0.0, -0.6, 0.6, 0.0),
    Keyframe(0.6, 1.5, _OVERHEAD, 0.0, -2.0, 2.6, 0.0),
    Keyframe(0.6, 3.2, _OVERHEAD, 0.0, -2.7, 2.9, 0.6),
    Keyframe(0.6, 3.7, _OVERHEAD, 0.0, -2.2, 2.7, 1.3),
    _SQUAT,
)
GETUP_HOLD_S = 0.6  # s in the squat before rising
GETUP_RISE_S = 1.5  # s from the squat to the standing pose
GETUP_STAND_S = 0.3  # s standing before the get-up is judged


@dataclass(frozen=True)
class HumanoidParams:
    """All OP3 controller parameters (and the HFO skills that drive the controller).

    ``hfo`` is the humanoid task's own HFO values, shaped like qcbrl_sim/data/hfo.yaml (sections
    physics, ball, player, offense, goalkeeper, defender, rules, start): they replace those keys
    of the fast world's parameters in a humanoid world
    (:func:`qcbrl_core.domains.soccer.params.hfo_params_with`).
    """

    gait: GaitParams = field(default_factory=GaitParams)
    kick: KickParams = field(default_factory=KickParams)
    fall: FallParams = field(default_factory=FallParams)
    soccer: SoccerSkillParams = field(default_factory=SoccerSkillParams)
    control_hz: float = 100.0
    hfo: dict = field(default_factory=dict)

    @classmethod
    def from_dict(cls, data: dict) -> HumanoidParams:
        """Build from a plain mapping (e.g. YAML), rejecting unknown or non-numeric keys."""
        if not isinstance(data, dict):
            raise ValueError(f"humanoid parameters must be a mapping, got {type(data).__name__}")
        parts = {
            "gait": GaitParams,
            "kick": KickParams,
            "fall": FallParams,
            "soccer": SoccerSkillParams,
        }
        kwargs: dict = {}
        for key, value in data.items():
            if key in parts:
                kwargs[key] = _section(parts[key], key, value)
            elif key == "control_hz":
                kwargs[key] = _number(key, value)
            elif key == "hfo":
                hfo_params_from_dict(value)  # names, types and ranges as qcbrl_sim/data/hfo.yaml's
                kwargs[key] = dict(value or {})
            else:
                raise ValueError(f"unknown humanoid parameter section {key!r}")
        params = cls(**kwargs)
        if not 10.0 <= params.control_hz <= 1000.0:
            raise ValueError(f"control_hz must be in [10, 1000], got {params.control_hz}")
        return params


def _number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"humanoid parameter {name!r} must be a finite number, got {value!r}")
    return float(value)


def _section(kind: type, name: str, data: object) -> object:
    if not isinstance(data, dict):
        raise ValueError(f"humanoid parameter section {name!r} must be a mapping")
    known = {f.name for f in fields(kind)}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"unknown keys in {name!r}: {sorted(unknown)}; known: {sorted(known)}")
    return kind(**{k: _number(f"{name}.{k}", v) for k, v in data.items()})


class Mode(enum.Enum):
    """What the controller is doing."""

    STAND = "stand"
    WALK = "walk"
    KICK = "kick"
    FALLEN = "fallen"
    GETUP = "getup"


def leg_ik(
    x: float, y: float, height: float, yaw: float, pitch_bias: float = 0.0
) -> tuple[float, ...]:
    """Inverse kinematics of one OP3 leg in the shared physical convention.

    Args:
        x: ankle ahead of the hip, m.
        y: ankle to the left of the hip (beyond its rest position), m.
        height: hip axis above the ankle axis, m.
        yaw: hip yaw (positive turns the foot's toes to the left), rad.
        pitch_bias: forward torso lean, rad (added to the hip pitch, removed at the ankle).

    Returns:
        (yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll), physical convention.
    """
    roll = math.atan2(y, height)
    h = math.hypot(y, height)
    d = min(math.hypot(x, h), THIGH + SHANK - 1e-6)
    cos_knee = (d * d - THIGH * THIGH - SHANK * SHANK) / (2.0 * THIGH * SHANK)
    knee = math.acos(max(-1.0, min(1.0, cos_knee)))
    alpha = math.atan2(x, h)
    beta = math.atan2(SHANK * math.sin(knee), THIGH + SHANK * math.cos(knee))
    hip_pitch = -(alpha + beta) - pitch_bias
    ankle_pitch = -(hip_pitch + knee) - pitch_bias
    return yaw, roll, hip_pitch, knee, ankle_pitch, -roll


def _set_leg(targets: np.ndarray, side: str, physical: tuple[float, ...]) -> None:
    """Write one leg's physical-convention angles into the actuator target vector."""
    for name, sign, value in zip(_LEG_JOINTS, _LEG_SIGNS[side], physical, strict=True):
        targets[_J[f"{side}_{name}"]] = sign * value


def torso_tilt(quat_wxyz: np.ndarray) -> tuple[float, float, float]:
    """Return (pitch, roll, up_z) of a torso quaternion: pitch > 0 leans forward, roll > 0 left."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    # Body z axis in world coordinates (third column of the rotation matrix).
    up_x = 2.0 * (x * z + w * y)
    up_y = 2.0 * (y * z - w * x)
    up_z = 1.0 - 2.0 * (x * x + y * y)
    # Express the tilt in the heading frame (yaw removed).
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    c, s = math.cos(yaw), math.sin(yaw)
    fwd = c * up_x + s * up_y
    left = -s * up_x + c * up_y
    return math.atan2(fwd, up_z), math.atan2(-left, up_z), up_z


def keyframe_targets(stand_pose: np.ndarray, key: Keyframe) -> np.ndarray:
    """The 20 actuator targets of a get-up key pose (head level, legs and arms symmetric)."""
    targets = stand_pose.copy()
    targets[_J["head_pan"]] = targets[_J["head_tilt"]] = 0.0
    targets[_J["l_sho_pitch"]], targets[_J["r_sho_pitch"]] = -key.arm, key.arm
    targets[_J["l_sho_roll"]], targets[_J["r_sho_roll"]] = key.arm_roll, -key.arm_roll
    targets[_J["l_el"]], targets[_J["r_el"]] = -key.elbow, key.elbow
    ankle = -(key.hip + key.knee) - key.lean
    for side in ("l", "r"):
        _set_leg(targets, side, (0.0, 0.0, key.hip, key.knee, ankle, 0.0))
    return targets


def lying_on_front(quat_wxyz: np.ndarray) -> bool:
    """True when the torso's front (its x axis) points down: the robot lies face down."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    return 2.0 * (x * z - w * y) < 0.0


def _smooth(s: float) -> float:
    """Cubic ease 0 -> 1 on s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


class Op3Controller:
    """Gait, kick and fall state machine of one OP3; call :meth:`update` once per control period.

    Args:
        params: controller parameters.
        stand_pose: the 20 joint targets of the standing keyframe (arms and head are taken from it).
    """

    def __init__(self, params: HumanoidParams, stand_pose: np.ndarray) -> None:
        if stand_pose.shape != (N_JOINTS,):
            raise ValueError(f"stand_pose must have {N_JOINTS} joint angles")
        self.params = params
        self.stand_pose = np.asarray(stand_pose, dtype=float).copy()
        self.falls = 0  # falls detected since construction (kept across resets)
        self.getups = 0  # get-ups that succeeded
        self.getup_failures = 0  # get-ups that ended with the robot still down
        self.reset()

    def reset(self) -> None:
        """Forget the command and any kick or fall; stand (the fall counter is kept)."""
        self.mode = Mode.STAND
        self.command = np.zeros(3)
        self.phase = 0.0
        self.blend = 0.0  # 0 = standing, 1 = full gait amplitude
        self.kick_time = 0.0
        self.kick_side = "r"
        self.kick_swing_s = self.params.kick.swing_s
        self.kick_settling = False  # a kick asked for while walking waits for the gait to stop
        self.fallen_time = 0.0
        self.attempts = 0  # get-ups tried since the last fall
        self.incapable = False  # every attempt failed: the referee must take the robot off
        self.getup_time = 0.0
        self.getup_keys: list[tuple[float, np.ndarray]] = []  # (end time, targets)
        self.head: tuple[float, float] | None = None  # (pan, tilt) of a look; None: walking head

    # Commands -------------------------------------------------------------------------------
    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Set the planar velocity command in the robot frame (clipped to the gait's limits).

        Raises:
            ValueError: a component is not finite.
        """
        cmd = np.array([vx, vy, wz], dtype=float)
        if not np.all(np.isfinite(cmd)):
            raise ValueError(f"velocity command must be finite, got {(vx, vy, wz)}")
        g = self.params.gait
        cmd[0] = min(max(cmd[0], -g.max_back_vx), g.max_vx)
        cmd[1] = min(max(cmd[1], -g.max_vy), g.max_vy)
        cmd[2] = min(max(cmd[2], -g.max_wz), g.max_wz)
        self.command = cmd

    def start_kick(self, side: str, strength: float = 1.0) -> bool:
        """Start a kick with the ``"l"`` or ``"r"`` foot; returns False if busy or fallen.

        Args:
            side: kicking foot.
            strength: in (0, 1]; the swing lasts ``swing_s / strength``.
        """
        if side not in ("l", "r"):
            raise ValueError(f"kick side must be 'l' or 'r', got {side!r}")
        if not 0.0 < strength <= 1.0:
            raise ValueError(f"kick strength must be in (0, 1], got {strength}")
        if self.mode in (Mode.KICK, Mode.FALLEN, Mode.GETUP):
            return False
        k = self.params.kick
        self.mode = Mode.KICK
        self.kick_side = side
        self.kick_time = 0.0
        self.kick_swing_s = k.swing_s / strength
        # Switching from a stride straight into the weight shift throws the robot over: a kick
        # asked for while walking first ramps the gait down to standing (``gait.ramp_s``).
        self.kick_settling = self.blend > 0.0
        self.command = np.zeros(3)
        return True

    def look(self, pan: float, tilt: float) -> None:
        """Point the head: ``pan`` (left positive, clipped to ``gait.max_head_pan``) and ``tilt``
        (negative looks down), until :meth:`look_ahead`; the gait and the kick keep running.

        Raises:
            ValueError: an angle is not finite.
        """
        if not (math.isfinite(pan) and math.isfinite(tilt)):
            raise ValueError(f"head angles must be finite, got pan {pan!r}, tilt {tilt!r}")
        limit = self.params.gait.max_head_pan
        self.head = (min(max(pan, -limit), limit), tilt)

    def look_ahead(self) -> None:
        """Back to the walking head: no pan, ``gait.head_tilt``."""
        self.head = None

    @property
    def kick_duration(self) -> float:
        """Total duration of a full-strength kick, s."""
        k = self.params.kick
        return k.shift_s + k.windup_s + k.swing_s + k.recover_s

    # Control --------------------------------------------------------------------------------
    def update(
        self, dt: float, quat_wxyz: np.ndarray, gyro: np.ndarray, height: float
    ) -> np.ndarray:
        """Advance by ``dt`` seconds and return the 20 actuator targets.

        Args:
            dt: control period, s.
            quat_wxyz: torso orientation (world frame).
            gyro: torso angular velocity in the torso frame, rad/s.
            height: torso origin height over the ground, m.
        """
        pitch, roll, up_z = torso_tilt(quat_wxyz)
        f = self.params.fall
        if self.mode is Mode.GETUP:
            return self._getup_targets(dt, quat_wxyz, up_z, height)
        if self.mode is not Mode.FALLEN and (up_z < f.min_up_z or height < f.min_height):
            self.mode = Mode.FALLEN
            self.fallen_time = 0.0
            self.attempts = 0
            self.falls += 1
        if self.mode is Mode.FALLEN:
            self.fallen_time += dt
            if not self.incapable and self.fallen_time >= f.settle_s:
                self._start_getup(quat_wxyz)
            return self.stand_pose.copy()
        if self.mode is Mode.KICK and self.kick_settling:
            self.command = np.zeros(3)
            targets = self._gait_targets(dt, pitch, roll, gyro)
            self.kick_settling = self.blend > 0.0
            self.mode = Mode.KICK
            return targets
        if self.mode is Mode.KICK:
            return self._kick_targets(dt, pitch, roll, gyro)
        return self._gait_targets(dt, pitch, roll, gyro)

    def _start_getup(self, quat_wxyz: np.ndarray) -> None:
        """Begin the get-up for the side the robot lies on (front or back)."""
        keys = GETUP_FRONT if lying_on_front(quat_wxyz) else GETUP_BACK
        self.mode = Mode.GETUP
        self.attempts += 1
        self.getup_time = 0.0
        end, self.getup_keys = 0.0, []
        for key in keys:
            end += key.duration
            self.getup_keys.append((end, keyframe_targets(self.stand_pose, key)))
        end += GETUP_HOLD_S
        self.getup_keys.append((end, self.getup_keys[-1][1]))
        end += GETUP_RISE_S
        self.getup_keys.append((end, self.stand_pose.copy()))
        self.getup_keys.append((end + GETUP_STAND_S, self.stand_pose.copy()))
        self.command = np.zeros(3)
        self.blend, self.phase = 0.0, 0.0

    def _getup_targets(
        self, dt: float, quat_wxyz: np.ndarray, up_z: float, height: float
    ) -> np.ndarray:
        """Play the get-up key poses; at the end, stand (success) or lie again (failure: another
        attempt, or :attr:`incapable` once ``fall.getup_attempts`` have failed)."""
        self.getup_time += dt
        start, prev = 0.0, self.stand_pose  # a get-up starts from the standing pose
        for end, targets in self.getup_keys:
            if self.getup_time < end:
                u = _smooth((self.getup_time - start) / max(end - start, 1e-9))
                return prev + (targets - prev) * u
            start, prev = end, targets
        f = self.params.fall
        if up_z > f.getup_up_z and height > f.getup_height:
            self.mode = Mode.STAND
            self.getups += 1
            return self._gait_targets(dt, 0.0, 0.0, np.zeros(3))
        self.getup_failures += 1
        self.mode = Mode.FALLEN
        self.fallen_time = 0.0
        self.incapable = self.attempts >= f.getup_attempts
        return self.stand_pose.copy()

    @property
    def down(self) -> bool:
        """True while the robot lies or gets up (it neither walks, kicks nor takes the ball)."""
        return self.mode in (Mode.FALLEN, Mode.GETUP)

    def _feedback(self, pitch: float, roll: float, gyro: np.ndarray) -> tuple[float, float]:
        g = self.params.gait
        pitch_fb = g.pitch_kp * pitch + g.pitch_kd * float(gyro[1])
        roll_fb = g.roll_kp * roll + g.roll_kd * float(gyro[0])
        return pitch_fb, roll_fb

    def _base_targets(self, head_tilt: float) -> np.ndarray:
        targets = self.stand_pose.copy()
        targets[_J["head_tilt"]] = head_tilt  # negative tilts the head down
        if self.head is not None:
            targets[_J["head_pan"]], targets[_J["head_tilt"]] = self.head
        return targets

    def _gait_targets(self, dt: float, pitch: float, roll: float, gyro: np.ndarray) -> np.ndarray:
        g = self.params.gait
        moving = bool(np.any(np.abs(self.command) > 1e-6))
        rate = dt / max(g.ramp_s, 1e-6)
        self.blend = min(1.0, self.blend + rate) if moving else max(0.0, self.blend - rate)
        if self.blend > 0.0 or moving:
            self.phase = (self.phase + g.frequency_hz * dt) % 1.0
        elif self.phase != 0.0:
            self.phase = 0.0
        self.mode = Mode.WALK if self.blend > 0.0 else Mode.STAND
        b = self.blend
        stride_x = g.stride_gain * self.command[0] / (2.0 * g.frequency_hz) * b
        stride_y = g.stride_gain * self.command[1] / (2.0 * g.frequency_hz) * b
        stride_yaw = self.command[2] / (2.0 * g.frequency_hz) * b
        sway = b * g.sway * math.sin(2.0 * math.pi * (self.phase + g.sway_phase))
        pitch_fb, roll_fb = self._feedback(pitch, roll, gyro)
        targets = self._base_targets(g.head_tilt)
        for side, offset in (("l", 0.0), ("r", 0.5)):
            s = (self.phase - offset) % 1.0  # this leg swings for s in [0, 0.5)
            if s < 0.5:
                u = _smooth(2.0 * s)
                along = -0.5 + u  # -1/2 -> +1/2 while swinging forwards
                lift = b * g.step_height * math.sin(2.0 * math.pi * s)
            else:
                along = 0.5 - 2.0 * (s - 0.5)  # +1/2 -> -1/2 in stance
                lift = 0.0
            outward = g.foot_y if side == "l" else -g.foot_y
            x = g.foot_x + stride_x * along
            y = outward + sway + stride_y * along - roll_fb
            yaw = stride_yaw * along
            phys = list(leg_ik(x, y, g.hip_height - lift, yaw, g.torso_lean))
            phys[4] += pitch_fb
            _set_leg(targets, side, tuple(phys))
        arm = g.arm_swing * stride_x * math.sin(2.0 * math.pi * self.phase)
        targets[_J["l_sho_pitch"]] += arm
        targets[_J["r_sho_pitch"]] += arm
        return targets

    def _kick_targets(self, dt: float, pitch: float, roll: float, gyro: np.ndarray) -> np.ndarray:
        """Kick phases: shift weight and lift, draw back, swing through the ball, recover."""
        g, k = self.params.gait, self.params.kick
        self.kick_time += dt
        t = self.kick_time
        t1 = k.shift_s
        t2 = t1 + k.windup_s
        t3 = t2 + self.kick_swing_s
        t4 = t3 + k.recover_s
        if t < t1:
            shift = _smooth(t / t1)
            lift, swing_x = k.lift * shift, 0.0
        elif t < t2:
            shift, lift = 1.0, k.lift
            swing_x = k.back_x * _smooth((t - t1) / k.windup_s)
        elif t < t3:
            shift, lift = 1.0, k.lift
            swing_x = k.back_x + (k.forward_x - k.back_x) * (t - t2) / self.kick_swing_s
        elif t < t4:
            u = _smooth((t - t3) / k.recover_s)
            shift, lift = 1.0 - u, k.lift * (1.0 - u)
            swing_x = k.forward_x * (1.0 - u)
        else:
            self.mode = Mode.STAND
            self.blend = 0.0
            self.phase = 0.0
            return self._gait_targets(dt, pitch, roll, gyro)
        pitch_fb, roll_fb = self._feedback(pitch, roll, gyro)
        kick, support = self.kick_side, ("l" if self.kick_side == "r" else "r")
        # The hips move over the support foot: both feet move towards the kicking side.
        toward_kick = 1.0 if kick == "l" else -1.0
        y = toward_kick * k.shift_y * shift - roll_fb
        targets = self._base_targets(g.head_tilt)
        sup = list(leg_ik(g.foot_x, y, g.hip_height, 0.0, g.torso_lean))
        sup[4] += pitch_fb
        _set_leg(targets, support, tuple(sup))
        kic = list(leg_ik(g.foot_x + swing_x, y, g.hip_height - lift, 0.0, g.torso_lean))
        kic[4] += pitch_fb
        _set_leg(targets, kick, tuple(kic))
        return targets
