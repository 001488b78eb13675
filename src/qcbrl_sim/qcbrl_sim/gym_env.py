"""Half Field Offense as Gymnasium environments: ``qcbrl/HFO-1v0-v0``, ``-1v1-v0``, ``-1v2-v0``.

Registered by :mod:`qcbrl_core.gym_envs` (import it, or use
``gymnasium.make("qcbrl_core.gym_envs:qcbrl/HFO-1v1-v0")``). :class:`HfoGymEnv` wraps the
experiments' :class:`~qcbrl_sim.hfo_env.HfoEnv`: ``reset(seed=s)`` seeds its generator exactly
as ``HfoEnv(seed=s)`` does, so a seeded run replays the experiments' episodes.

* observation: the paper's four features (dist(Ag,G), ang(Ag,G), ang(Ag,OG), dist(Ag,Op))
  normalised to [-1, 1], a float64 ``Box(4)``; the qualitative problem through
  :class:`qcbrl_core.gym_envs.QualitativeObservation` (``MultiDiscrete([49, 6, 6])``);
* action: ``Discrete(2)``, 0 = DRIBBLE, 1 = SHOOT;
* reward: -0.1 per action, +100 at a goal, -500 at any other end (section 5.1.2);
* ``info``: ``features`` (raw), ``qualitative``, and at the end ``success``, ``outcome``
  (``GOAL``, ``CAPTURED_BY_DEFENSE``, ``OUT_OF_BOUNDS``, ``OUT_OF_TIME``), ``near_miss``,
  ``decisions``, ``duration``;
* ``render_mode="rgb_array"``: a top view of the attacked half (field, lines, goal, ball and
  players in the paper's colours), drawn with numpy (no camera, no OpenGL).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from qcbrl_core.domains.soccer.features import hfo_problem_space
from qcbrl_core.domains.soccer.params import HfoParams
from qcbrl_core.gym_envs import QcbrlGymEnv
from qcbrl_core.qualitative import EopraConfig
from qcbrl_sim.hfo_env import HfoEnv
from qcbrl_sim.world import Role

#: Pixels per metre of the overview.
PX_PER_M = 50
_MARGIN = 0.3  # m of surround drawn beyond the half field
_COLOURS = {
    "grass": (40, 130, 50),
    "line": (235, 235, 235),
    "post": (240, 210, 30),
    "ball": (255, 140, 0),
    Role.ATTACKER: (250, 250, 250),
    Role.DEFENDER: (220, 40, 200),
    Role.GOALKEEPER: (220, 30, 30),
}


class HfoGymEnv(QcbrlGymEnv):
    """HFO 1v0 / 1v1 / 1v2 as a Gymnasium environment (see the module docstring).

    Args:
        scenario: ``"1v0"``, ``"1v1"`` or ``"1v2"``.
        fidelity: ``"fast"`` (the experiments') or ``"humanoid"`` (OP3 players; slow).
        params: HFO parameters (default ``qcbrl_sim/data/hfo.yaml``).
        eopra: EOPRA discretisation of the qualitative problem (the paper's by default).
        render_mode: ``None`` or ``"rgb_array"``.
        goal_reward: Reward at a goal.
        fail_reward: Reward at any other episode end.
        step_reward: Reward of every action.
    """

    core: HfoEnv

    def __init__(
        self,
        scenario: str = "1v0",
        fidelity: str = "fast",
        params: HfoParams | None = None,
        eopra: EopraConfig | None = None,
        render_mode: str | None = None,
        goal_reward: float = 100.0,
        fail_reward: float = -500.0,
        step_reward: float = -0.1,
    ) -> None:
        core = HfoEnv(
            scenario,
            params,
            fidelity=fidelity,
            goal_reward=goal_reward,
            fail_reward=fail_reward,
            step_reward=step_reward,
            eopra=eopra,
        )
        super().__init__(
            core, hfo_problem_space(eopra), -np.ones(4), np.ones(4), core.n_actions, render_mode
        )
        self.action_names = core.actions

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (a seeded random HFO start; the agent then controls the ball)."""
        out = super().reset(seed=seed, options=options)
        # One generator: the one HfoEnv draws starts and kick noise from.
        self._np_random = self.core.rng
        return out

    def _frame(self) -> np.ndarray:
        """Top view of the attacked half, x to the right, y up (goal on the right)."""
        geo = self.core.geometry
        x0, x1 = -_MARGIN, geo.goal_x + geo.goal_depth + _MARGIN
        y0, y1 = -geo.width / 2 - _MARGIN, geo.width / 2 + _MARGIN
        w, h = round((x1 - x0) * PX_PER_M), round((y1 - y0) * PX_PER_M)
        img = np.empty((h, w, 3), dtype=np.uint8)
        img[:] = _COLOURS["grass"]
        cols = (np.arange(w) + 0.5) / PX_PER_M + x0
        rows = y1 - (np.arange(h) + 0.5) / PX_PER_M
        gx, gy = np.meshgrid(cols, rows)
        lw = 0.05
        half_w = geo.width / 2
        inside = (gx >= -lw) & (gx <= geo.goal_x + lw) & (np.abs(gy) <= half_w + lw)
        lines = inside & (
            (np.abs(gx) <= lw)  # half-way line
            | (np.abs(gx - geo.goal_x) <= lw)  # goal line
            | (np.abs(np.abs(gy) - half_w) <= lw)  # touch lines
        )
        img[lines] = _COLOURS["line"]
        for px, py in geo.posts:
            _disc(img, gx, gy, px, py, geo.post_radius * 2, _COLOURS["post"])
        for p in self.core.world.players:
            x, y, _ = p.pose()
            _disc(img, gx, gy, x, y, self.core.params.player.radius, _COLOURS[p.role])
        bx, by, _ = self.core.world.ball_position()
        _disc(img, gx, gy, bx, by, max(geo.ball_radius, 0.08), _COLOURS["ball"])
        return img


def _disc(
    img: np.ndarray,
    gx: np.ndarray,
    gy: np.ndarray,
    x: float,
    y: float,
    radius: float,
    colour: tuple[int, int, int],
) -> None:
    """Fill a disc of ``radius`` m at field point ``(x, y)``."""
    img[(gx - x) ** 2 + (gy - y) ** 2 <= radius**2] = colour
