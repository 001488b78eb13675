"""``qcbrl render scene BAG OUT.png``: the live view's 3D scene at a bag's decision, drawn to PNG.

The world state recorded at the first decision point of the bag (``sim/world_state`` with the
decision's stamp, else the last one before it) and the goal relation of the decision's
``perception/state`` (QWD with the reasoner's EOPRA) become the live view's scene entities
(:func:`qcbrl_bringup.live_view.scene_entities`, the same that make its foxglove.SceneUpdate),
drawn from above (:func:`~qcbrl_bringup.live_view.scene_png`). The README's picture of the scene.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``qcbrl render scene``."""
    p = argparse.ArgumentParser(prog="qcbrl render scene", description=__doc__.split("\n")[0])
    p.add_argument("bag", type=Path, help="a bag of qcbrl system --record")
    p.add_argument("out", type=Path, help="PNG to write")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    from qcbrl_bringup.live_view import scene_entities, scene_png, world_view
    from qcbrl_bringup.report import system_eopra
    from qcbrl_core.domains.soccer.features import QualitativeDiscretiser, problem_names
    from qcbrl_reasoner.reasoner_core import goal_unobserved, state_features
    from qcbrl_ros import names
    from qcbrl_ros.bags.reader import BagReader, deserialize
    from qcbrl_ros.bags.writer import BagError
    from qcbrl_ros.soccer_state import state_from_msg
    from qcbrl_ros.sync import stamp_ns

    decision_topic, world_topic = f"/{names.DECISION_POINT}", f"/{names.WORLD_STATE}"
    topics = [decision_topic, world_topic, f"/{names.PERCEPTION_STATE}"]
    try:
        with BagReader(args.bag) as reader:
            missing = [t for t in topics if t not in reader.topics]
            if missing:
                print(f"qcbrl render scene: {args.bag}: no {', '.join(missing)}", file=sys.stderr)
                return 2
            decision, worlds, states = None, [], []
            for m in reader.messages(topics):
                # With the recorded definition (a bag may predate fields added since).
                msg = deserialize(m)
                if m.topic == decision_topic and decision is None:
                    decision = msg
                elif m.topic == world_topic:
                    worlds.append(msg)
                elif msg.decision_id > 0:
                    states.append(msg)
    except (BagError, FileNotFoundError) as exc:
        print(f"qcbrl render scene: {exc}", file=sys.stderr)
        return 2
    if decision is None or not worlds:
        print(
            f"qcbrl render scene: {args.bag}: no decision point with a world state", file=sys.stderr
        )
        return 2

    def stamp(msg: Any) -> int:
        return stamp_ns(msg.header.stamp)

    at = stamp(decision)
    world = max((w for w in worlds if stamp(w) <= at), key=stamp, default=worlds[0])
    eopra = system_eopra()
    relation, label = None, "goal out of view"
    state = next((s for s in states if s.decision_id == decision.decision_id), None)
    if state is not None and not goal_unobserved(state_from_msg(state)):
        problem = QualitativeDiscretiser(eopra)(state_features(state_from_msg(state)))
        relation = problem[0]
        label = ", ".join(f"{k} {v}" for k, v in problem_names(problem, eopra).items())
    title = (
        f"{args.bag.name}: episode {decision.episode_id}, decision {decision.decision_id} ({label})"
    )
    png = scene_png(scene_entities(world_view(world), eopra, relation), title)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_bytes(png)
    print(f"written: {args.out}")
    return 0
