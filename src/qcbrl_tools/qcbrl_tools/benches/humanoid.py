"""``qcbrl bench sim --fidelity humanoid``: speed, camera rate, gait and kick of the OP3 robots.

Measures, on one core (CPU seconds of this process; Mesa llvmpipe limited to one thread):

* ``real_time_factor``: simulated / CPU seconds of three OP3s walking, with a ball, no rendering;
* ``upright_fraction`` and ``walk_speed_mps``: the same 60 s walk (forward command with seeded
  random turns), fraction of control ticks with every robot upright and mean path speed;
* ``camera_fps``: head-camera frames per second at 320 x 240 (render + read-back);
* ``kick_distance_m``: the shortest ball travel over kicks from several ball placements;
* ``robot_contact_detected``, ``max_penetration_m``: one OP3 walks into another standing one
  (body primitives, issue 18); the deepest robot-robot contact of any control period;
* ``getup_success_rate``, ``getup_time_s_median``: forced falls (a push on the torso, half
  forwards, half backwards), the share that stood up by themselves before the referee's
  incapable-player rule, and the median simulated time from the fall to standing.

Also runnable as ``python -m qcbrl_tools.benches.humanoid --json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "1")  # llvmpipe on one core

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from qcbrl_sim.camera import CameraSettings, HeadCamera, render_overview  # noqa: E402
from qcbrl_sim.humanoid_players import HumanoidScene  # noqa: E402

ROLES = (("attacker", "attacker"), ("defender", "defender"), ("goalkeeper", "goalkeeper"))
KICK_PLACEMENTS = ((0.17, -0.05), (0.20, 0.06), (0.20, 0.0), (0.15, -0.09))


#: Lateral spacing of the walking robots' lanes, m: with bodies (issue 18), robots 1.5 m or 3 m
#: apart met within the 60 s of seeded turns and fell over each other (at 3 m: 9 falls, upright
#: 0.48); the walk measures the gait (``walk_min_separation_m`` says the robots stayed apart),
#: the contact bench the collisions.
WALK_LANE_SPACING = 5.0


def bench_walk(seconds: float, vx: float, seed: int) -> dict[str, float]:
    """Three OP3s walk for ``seconds``; returns RTF, upright fraction and mean path speed."""
    scene = HumanoidScene(ROLES, ball=True)
    rng = np.random.default_rng(seed)
    for i, p in enumerate(scene.players):
        p.set_pose(-4.0, WALK_LANE_SPACING * (i - 1), 0.0)
    scene.place_ball(0.0, 5.0)
    scene.step(0.5)
    period = 3.0
    upright, ticks, path = 0, 0, np.zeros(len(scene.players))
    last = np.array([p.pose()[:2] for p in scene.players])
    separation = math.inf
    cpu0 = time.process_time()
    t = 0.0
    while t < seconds - 1e-9:
        for p in scene.players:
            p.command(vx, 0.0, float(rng.uniform(-0.3, 0.3)))
        for _ in range(int(round(period))):
            for _ in range(10):  # 0.1 s chunks for the upright count
                scene.step(0.1)
                ticks += 1
                upright += all(not p.fallen for p in scene.players)
            now = np.array([p.pose()[:2] for p in scene.players])
            path += np.hypot(*(now - last).T)
            gaps = now[:, None, :] - now[None, :, :]
            dist = np.hypot(gaps[..., 0], gaps[..., 1]) + np.eye(len(now)) * 1e9
            separation = min(separation, float(dist.min()))
            last = now
        t += period
    cpu = time.process_time() - cpu0
    return {
        "real_time_factor": seconds / cpu,
        "upright_fraction": upright / ticks,
        "walk_speed_mps": float(np.mean(path) / seconds),
        "falls": float(sum(p.controller.falls for p in scene.players)),
        "walk_seconds": seconds,
        "walk_min_separation_m": separation,
        "timestep": float(scene.model.opt.timestep),
    }


def bench_camera(frames: int, settings: CameraSettings) -> dict[str, float]:
    """Head-camera frames per CPU-second of the attacker looking at the ball and the others."""
    scene = HumanoidScene(ROLES, ball=True)
    scene.players[0].set_pose(0.0, 0.0, 0.0)
    scene.players[1].set_pose(1.2, 0.3, math.pi)
    scene.players[2].set_pose(2.0, -0.3, math.pi)
    scene.place_ball(0.6, 0.0)
    scene.step(0.5)
    camera = HeadCamera(scene.model, "attacker_egocentric", settings)
    try:
        camera.render(scene.data)  # warm-up (GL context, shaders)
        cpu0, wall0 = time.process_time(), time.perf_counter()
        for _ in range(frames):
            camera.render(scene.data)
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    finally:
        camera.close()
    return {
        "camera_fps": frames / max(cpu, wall),
        "camera_size": f"{settings.width}x{settings.height}",
    }


def bench_kick(seconds: float = 7.0) -> dict[str, object]:
    """Ball travel after one full-power kick from each of :data:`KICK_PLACEMENTS`."""
    scene = HumanoidScene(ROLES[:1], ball=True)
    p = scene.players[0]
    distances = []
    for bx, by in KICK_PLACEMENTS:
        p.set_pose(0.0, 0.0, 0.0)
        scene.place_ball(bx, by)
        scene.step(0.6)
        start = np.array(scene.ball_position()[:2])
        if not p.kick(0.0, p.params.kick.full_power):
            distances.append(0.0)
            continue
        scene.step(seconds)
        distances.append(float(np.hypot(*(np.array(scene.ball_position()[:2]) - start))))
    return {"kick_distance_m": min(distances), "kick_distances_m": distances}


def robot_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> list[float]:
    """Penetration depths (m, >= 0) of the current contacts between two different robots."""
    root = model.body_rootid
    depths = []
    for c in data.contact[: data.ncon]:
        r1, r2 = int(root[model.geom_bodyid[c.geom1]]), int(root[model.geom_bodyid[c.geom2]])
        if r1 != r2 and r1 != 0 and r2 != 0:
            depths.append(max(0.0, -float(c.dist)))
    return depths


def bench_contact(seconds: float = 8.0, vx: float = 0.15) -> dict[str, object]:
    """The attacker walks at ``vx`` into the standing defender 0.8 m ahead (facing it)."""
    scene = HumanoidScene(ROLES[:2], ball=False)
    walker, standing = scene.players
    walker.set_pose(0.0, 0.0, 0.0)
    standing.set_pose(0.8, 0.0, math.pi)
    scene.step(0.5)
    walker.command(vx, 0.0, 0.0)
    touched, deepest, periods = 0, 0.0, int(round(seconds / 0.01))
    for _ in range(periods):
        scene.step(0.01)
        depths = robot_contacts(scene.model, scene.data)
        touched += bool(depths)
        deepest = max([deepest, *depths])
    return {
        "robot_contact_detected": touched > 0,
        "robot_contact_periods": touched,
        "max_penetration_m": deepest,
        "contact_falls": float(walker.controller.falls + standing.controller.falls),
        "contact_gap_m": float(standing.pose()[0] - walker.pose()[0]),
    }


def bench_getup(falls: int, seed: int, push_n: float = 12.0, limit_s: float = 20.0) -> dict:
    """``falls`` forced falls of one OP3 (a ``push_n`` N push on the torso for 0.3 s, forwards
    for the even ones, backwards for the odd ones, in a seeded random direction within 0.3 rad
    of that); a success stands again (get-up finished) without the referee taking it off."""
    scene = HumanoidScene(ROLES[:1], ball=False)
    p = scene.players[0]
    rng = np.random.default_rng(seed)
    force = scene.data.xfrc_applied[p.body_id]
    times, successes, fallen_count = [], 0, 0
    for i in range(falls):
        p.set_pose(0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
        scene.step(0.5)
        yaw = p.pose()[2] + (0.0 if i % 2 == 0 else math.pi) + float(rng.uniform(-0.3, 0.3))
        force[:2] = (push_n * math.cos(yaw), push_n * math.sin(yaw))
        scene.step(0.3)
        force[:] = 0.0
        t_fall = None
        for _ in range(int(round(limit_s / 0.01))):
            scene.step(0.01)
            if t_fall is None and p.fallen:
                t_fall = scene.time
            if t_fall is not None and (p.standing or p.off_field):
                break
        fallen_count += t_fall is not None
        if t_fall is not None and p.standing and not p.off_field:
            successes += 1
            times.append(scene.time - t_fall)
    return {
        "getup_falls": falls,
        "getup_fell": fallen_count,
        "getup_success_rate": successes / max(fallen_count, 1),
        "getup_time_s_median": float(np.median(times)) if times else float("nan"),
        "getup_time_s_max": float(max(times)) if times else float("nan"),
        "getup_failed_attempts": p.controller.getup_failures,
        "getup_referee_removals": p.resets,
    }


def save_images(out_dir: str | Path, seed: int = 0) -> list[Path]:
    """Write a head-camera frame and an overview of a 1v2 humanoid start on the field (PNGs)."""
    import cv2

    from qcbrl_sim.world import PlayerSpec, Role, SoccerWorld

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    players = [
        PlayerSpec("attacker", Role.ATTACKER),
        PlayerSpec("defender", Role.DEFENDER),
        PlayerSpec("goalkeeper", Role.GOALKEEPER),
    ]
    world = SoccerWorld(players, "humanoid")
    x0 = world.geometry.goal_x - 2.2
    world.reset(
        (x0 + 0.45, 0.1),
        {
            "attacker": (x0, 0.0, 0.0),
            "defender": (x0 + 1.2, -0.4, math.pi),
            "goalkeeper": (world.geometry.goal_x - 0.3, 0.0, math.pi),
        },
    )
    world.by_name["attacker"].command(0.1, 0.0, 0.0)
    world.step(int(round(1.0 / world.params.physics.timestep)))
    camera = HeadCamera(world.model, "attacker_egocentric")
    try:
        frame = camera.render(world.data)
    finally:
        camera.close()
    overview = render_overview(
        world.model, world.data, 480, 300, (x0 + 1.0, 0.0, 0.2), 3.2, 25.0, -28.0
    )
    paths = [out / "humanoid_head_camera.png", out / "humanoid_overview.png"]
    for path, image in zip(paths, (frame, overview), strict=True):
        cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return paths


def _strip(frames: list[np.ndarray]) -> np.ndarray:
    return np.hstack(frames)


def save_body_images(out_dir: str | Path, size: tuple[int, int] = (240, 180)) -> list[Path]:
    """Write frame strips (PNGs, detailed meshes) of a collision (the contact bench: the
    attacker walks into the standing defender) and of the front and back get-ups."""
    import cv2

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    w, h = size

    def view(scene: HumanoidScene, at: tuple[float, float, float], azimuth: float) -> np.ndarray:
        return render_overview(scene.model, scene.data, w, h, at, 0.95, azimuth, -12.0)

    scene = HumanoidScene(ROLES[:2], ball=False)
    walker, standing = scene.players
    walker.set_pose(0.0, 0.0, 0.0)
    standing.set_pose(0.8, 0.0, math.pi)
    scene.step(0.5)
    walker.command(0.15, 0.0, 0.0)
    frames = []
    for t in (2.0, 1.6, 0.6, 0.6):  # approach, contact, pushed back, after
        scene.step(t)
        frames.append(view(scene, (0.45, 0.0, 0.2), 90.0))
    paths = [out / "humanoid_collision.png"]
    strips = [_strip(frames)]
    for forwards, name in ((True, "humanoid_getup_front.png"), (False, "humanoid_getup_back.png")):
        scene = HumanoidScene(ROLES[:1], ball=False)
        p = scene.players[0]
        p.set_pose(0.0, 0.0, math.pi / 2)  # side view: the camera looks along +y
        scene.step(0.5)
        force = scene.data.xfrc_applied[p.body_id]
        yaw = p.pose()[2] + (0.0 if forwards else math.pi)
        force[:2] = (12.0 * math.cos(yaw), 12.0 * math.sin(yaw))
        scene.step(0.3)
        force[:] = 0.0
        frames = []
        for t in (0.9, 1.2, 1.2, 1.2, 1.4, 2.0):
            scene.step(t)
            x, y, _ = p.pose()
            frames.append(view(scene, (x, y, 0.15), 0.0))
        paths.append(out / name)
        strips.append(_strip(frames))
    for path, image in zip(paths, strips, strict=True):
        cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return paths


def run_humanoid_bench(args: argparse.Namespace) -> dict:
    """Run every humanoid benchmark; ``args`` may carry ``seconds``, ``frames`` and ``seed``."""
    seconds = float(getattr(args, "seconds", 60.0) or 60.0)
    frames = int(getattr(args, "frames", 200) or 200)
    seed = int(getattr(args, "seed", 0) or 0)
    vx = float(getattr(args, "walk_vx", 0.15) or 0.15)
    if seconds <= 0 or frames <= 0:
        raise ValueError("--seconds and --frames must be positive")
    result: dict = {"fidelity": "humanoid", "robots": len(ROLES)}
    result.update(bench_walk(seconds, vx, seed))
    result.update(bench_camera(frames, CameraSettings()))
    result.update(bench_kick())
    result.update(bench_contact())
    result.update(bench_getup(int(getattr(args, "falls", 20) or 20), seed))
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Command line of the humanoid benchmark."""
    ap = argparse.ArgumentParser(prog="qcbrl bench sim --fidelity humanoid", description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated walking time")
    ap.add_argument("--frames", type=int, default=200, help="camera frames to render")
    ap.add_argument("--walk-vx", type=float, default=0.15, help="forward command, m/s")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--falls", type=int, default=20, help="forced falls of the get-up bench")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--images", metavar="DIR", help="also write example PNGs into DIR")
    args = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.images:
        for path in [*save_images(args.images, args.seed), *save_body_images(args.images)]:
            print(f"wrote {path}", file=sys.stderr)
    try:
        res = run_humanoid_bench(args)
    except ValueError as err:
        print(f"qcbrl bench sim: {err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:20s} {v:.3f}" if isinstance(v, float) else f"{k:20s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
