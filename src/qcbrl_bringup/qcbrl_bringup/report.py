"""The run report: ``results/run/report.html``, one self-contained page of a ``qcbrl system`` run.

Sections (each a ``<section id=...>``): the run (``summary``), the learning curve
(``learning-curve``), the outcomes beside the paper's section 5.1.3 case study (``outcomes``),
the case base with each case's problem drawn as its EOPRA regions around the attacker
(``case-base``) and head-camera frames with the detections drawn (``camera-frames``). Inline CSS,
every image a base64 PNG data URI, no script and nothing fetched from the network.

``qcbrl system`` writes it at the end of a run; ``qcbrl report DIR`` writes it again from the
files of a run folder (``summary.json``, ``episodes.csv``, ``learning.png``, the case base,
``case_uses.json`` and ``frames/``), ``--time`` says how long that took.
"""

from __future__ import annotations

import argparse
import base64
import csv
import html
import io
import json
import math
import sqlite3
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from qcbrl_core.domains.soccer.features import problem_names
from qcbrl_core.qualitative import EopraConfig, distance_ring, relation_region

#: The paper's section 5.1.3 (DARwIn-OP, 5 trials of 10 episodes, mean and standard deviation;
#: docs/results/humanoid_case_study.md): what the run's outcomes are shown beside.
PAPER_CASE_STUDY: dict[str, tuple[float, float | None]] = {
    "goals": (4.4, 1.14),
    "out_of_bounds": (2.8, 1.3),
    "near_misses": (2.8, 1.3),
    "cases": (20.8, None),
}
#: The paper's episodes per trial in section 5.1.3.
PAPER_EPISODES = 10
#: The outcome rows of the table: summary.json key, label.
OUTCOME_ROWS = (
    ("goals", "goals"),
    ("out_of_bounds", "out of bounds"),
    ("near_misses", "near misses"),
    ("captured", "captured by the defence"),
    ("out_of_time", "out of time"),
    ("cases", "cases (end of trial)"),
)
ACTIONS = ("DRIBBLE", "SHOOT")
#: Files of a run folder the report reads.
CASE_USES = "case_uses.json"
FRAMES_DIR = "frames"
FRAMES_INDEX = "frames.json"

#: The page's Content-Security-Policy: nothing from the network, images only as data URIs.
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 72em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0; }
td, th { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
.cases, .frames { display: flex; flex-wrap: wrap; gap: 0.8em; }
figure { margin: 0; padding: 0.4em; border: 1px solid #ddd; background: #fafafa; }
figcaption { font-size: 0.85em; max-width: 20em; }
.note { color: #555; font-size: 0.9em; }
"""


@dataclass(frozen=True)
class StoredCase:
    """One case of the case-base file as the report shows it."""

    case_id: int
    problem: tuple[int, ...]
    action: int
    trust_tenths: int
    created_episode: int
    last_used_episode: int


def read_cases(path: Path) -> list[StoredCase]:
    """The cases of a case-base file (SQLite, opened read-only), by id; [] without the file."""
    if not path.is_file():
        return []
    conn = sqlite3.connect(f"file:{path.resolve()}?mode=ro", uri=True)
    try:
        rows = conn.execute(
            "SELECT id, problem, action, trust_tenths, created_episode, last_used_episode "
            "FROM cases ORDER BY id"
        ).fetchall()
    finally:
        conn.close()
    return [
        StoredCase(int(i), tuple(json.loads(p)), int(a), int(t), int(c), int(u))
        for i, p, a, t, c, u in rows
    ]


def png_uri(data: bytes) -> str:
    """A PNG as a ``data:`` URI."""
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _point(distance: float, bearing_deg: float) -> tuple[float, float]:
    """Picture coordinates of a point ``distance`` away at ``bearing_deg`` (counter-clockwise
    from the attacker's front, which points up)."""
    b = math.radians(bearing_deg)
    return -distance * math.sin(b), distance * math.cos(b)


def case_picture(problem: Sequence[int], eopra: EopraConfig, title: str = "") -> bytes:
    """The EOPRA regions of an HFO problem around the attacker (front up), as a PNG.

    The distance rings and orientation lines of ``eopra`` (scaled by its elevation); the goal's
    relation (orientation sector x distance ring) filled yellow with the goal drawn in it; the
    nearest opponent's distance ring hatched magenta.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Wedge

    rings = tuple(eopra.scaled_distance_boundaries)
    outer = rings[-1] * 1.35
    fig = Figure(figsize=(2.4, 2.4), dpi=80)
    ax = fig.add_axes((0.0, 0.0, 1.0, 0.9))
    ax.set_xlim(-outer, outer)
    ax.set_ylim(-outer, outer)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.add_patch(Circle((0, 0), outer, color="#3a8f3a"))
    goal, _, opponent = (int(x) for x in problem)

    lo, hi = distance_ring(opponent, eopra, outer)
    ax.add_patch(
        Wedge((0, 0), hi, 0, 360, width=hi - lo, facecolor="none", edgecolor="#d0f", hatch="///")
    )
    region = relation_region(goal, eopra, outer)
    if region is not None:
        a0, a1, lo, hi = region
        ax.add_patch(
            Wedge((0, 0), hi, 90 + a0, 90 + a1, width=hi - lo, color="#ffd21f", alpha=0.85)
        )
        mid, r = (a0 + a1) / 2.0, (lo + hi) / 2.0
        gx, gy = _point(r, mid)
        dx, dy = _point(0.25 * rings[-1], mid + 90.0)
        ax.plot([gx - dx, gx + dx], [gy - dy, gy + dy], color="#222", lw=2.5)
    for r in rings:
        ax.add_patch(Circle((0, 0), r, fill=False, color="white", lw=0.7))
    for e in eopra.orientation_edges_deg:
        x, y = _point(outer, e)
        ax.plot([0, x], [0, y], color="white", lw=0.7)
    ax.add_patch(Circle((0, 0), rings[0] * 0.6, color="white"))
    ax.annotate("", (0, rings[1]), (0, 0), arrowprops={"arrowstyle": "->", "color": "white"})
    if title:
        fig.suptitle(title, fontsize=8, y=0.99)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def outcome_table(summary: dict[str, Any]) -> str:
    """The run's outcomes (per its trial, and per 10 episodes) beside the paper's 5.1.3."""
    episodes = float(summary.get("episodes", 0)) or 1.0
    std = summary.get("std", {})
    head = (
        "<tr><th></th><th>paper 5.1.3 (DARwIn-OP, per 10 episodes)</th>"
        f"<th>this run (per trial of {episodes:g} episodes)</th>"
        "<th>this run, per 10 episodes</th></tr>"
    )
    rows = [head]
    for key, label in OUTCOME_ROWS:
        paper = PAPER_CASE_STUDY.get(key)
        p = "—" if paper is None else f"{paper[0]:g}" + (f" ± {paper[1]:g}" if paper[1] else "")
        value = float(summary.get(key, 0))
        spread = f" ± {std[key]:.1f}" if key in std else ""
        per10 = "—" if key == "cases" else f"{value * PAPER_EPISODES / episodes:.1f}"
        rows.append(
            f"<tr><td>{label}</td><td>{p}</td><td>{value:g}{spread}</td><td>{per10}</td></tr>"
        )
    return "<table>" + "".join(rows) + "</table>"


def case_section(cases: list[StoredCase], uses: dict[int, int], eopra: EopraConfig) -> str:
    """One figure per case: its EOPRA picture, problem names, action, trust and uses."""
    if not cases:
        return '<p class="note">The case base is empty at the end of the run.</p>'
    figures = []
    for c in cases:
        names = problem_names(c.problem, eopra)
        picture = case_picture(c.problem, eopra, f"case {c.case_id}")
        action = ACTIONS[c.action] if 0 <= c.action < len(ACTIONS) else str(c.action)
        figures.append(
            f'<figure class="case"><img alt="case {c.case_id}" src="{png_uri(picture)}">'
            f"<figcaption>goal <b>{names['goal']}</b>, open goal <b>{names['open_goal']}</b>, "
            f"opponent <b>{names['opponent']}</b> &rarr; <b>{action}</b>; trust "
            f"{c.trust_tenths / 10:.1f}; uses {uses.get(c.case_id, 0)}; retained in episode "
            f"{c.created_episode}, last used in {c.last_used_episode}</figcaption></figure>"
        )
    return '<div class="cases">' + "".join(figures) + "</div>"


def frame_section(frames_dir: Path) -> str:
    """The head-camera frames of ``frames_dir`` (``frames.json``: file and caption)."""
    index = frames_dir / FRAMES_INDEX
    entries = json.loads(index.read_text(encoding="utf-8")) if index.is_file() else []
    figures = []
    for e in entries:
        path = frames_dir / e["file"]
        if path.is_file():
            figures.append(
                f'<figure class="frame"><img alt="{html.escape(e["file"])}" '
                f'src="{png_uri(path.read_bytes())}"><figcaption>{html.escape(e["caption"])}'
                "</figcaption></figure>"
            )
    if not figures:
        return (
            '<p class="note">No head-camera frames: this run had no camera (fast fidelity or '
            "ground-truth state).</p>"
        )
    return '<div class="frames">' + "".join(figures) + "</div>"


def write_report(run_dir: Path, eopra: EopraConfig | None = None) -> Path:
    """Write ``run_dir/report.html`` from the run's files; returns its path."""
    from qcbrl_core.qualitative import DEFAULT_EOPRA

    cfg = eopra or DEFAULT_EOPRA
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    trials = int(summary.get("trials", 1))
    last = run_dir if trials == 1 else run_dir / f"trial_{trials}"
    uses_file = last / CASE_USES
    uses = {
        int(k): int(v)
        for k, v in (
            json.loads(uses_file.read_text(encoding="utf-8")) if uses_file.is_file() else {}
        ).items()
    }
    cases = read_cases(last / "case_base.sqlite")
    episodes = []
    if (run_dir / "episodes.csv").is_file():
        with (run_dir / "episodes.csv").open(encoding="utf-8") as f:
            episodes = list(csv.DictReader(f))
    learning = run_dir / "learning.png"
    curve = (
        f'<img alt="learning curve" src="{png_uri(learning.read_bytes())}">'
        if learning.is_file()
        else '<p class="note">No learning curve (no finished episode).</p>'
    )
    method = html.escape(str(summary.get("method", "")))
    scenario = html.escape(str(summary.get("scenario", "")))
    fidelity = html.escape(str(summary.get("fidelity", "")))
    case_note = "" if trials == 1 else f" (trial {trials} of {trials})"
    errors = "".join(f"<li>{html.escape(e)}</li>" for e in summary.get("errors", []))
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{CSP}">
<title>qcbrl run: {method}, {scenario}</title><style>{CSS}</style></head><body>
<h1>qcbrl run report: {method}, {scenario}, {fidelity} fidelity</h1>
<section id="summary"><h2>Run</h2>
<p>{len(episodes)} episodes in {trials} trial(s), {summary.get("decisions", 0):g} decisions
({summary.get("from_cases", 0):g} from cases), wall time {summary.get("wall_s", 0)} s.</p>
{f"<ul>{errors}</ul>" if errors else ""}</section>
<section id="learning-curve"><h2>Learning curve</h2>{curve}</section>
<section id="outcomes"><h2>Outcomes beside the paper (section 5.1.3)</h2>{outcome_table(summary)}
<p class="note">Near misses are counted beside the outcomes, as the referee reports them.</p>
</section>
<section id="case-base"><h2>Case base{case_note}: {len(cases)} cases</h2>
<p class="note">Each case's problem around the attacker (white, facing up): the goal's EOPRA
relation (yellow, with the goal), the nearest opponent's distance ring (magenta hatching); rings
and sector lines of EOPRA (distance boundaries x elevation {cfg.elevation:g}). Uses: decisions
that reused the case in this run.</p>
{case_section(cases, uses, cfg)}</section>
<section id="camera-frames"><h2>Head-camera frames</h2>
<p class="note">Decision frames with perception's detections drawn: ball (orange circle), posts
(yellow lines), robots (boxes by role).</p>
{frame_section(last / FRAMES_DIR)}</section>
</body></html>
"""
    out = run_dir / "report.html"
    out.write_text(page, encoding="utf-8")
    return out


def main(argv: list[str] | None = None) -> int:
    """``qcbrl report DIR``: write DIR/report.html again from a run folder."""
    p = argparse.ArgumentParser(
        prog="qcbrl report", description="Write the report page of a qcbrl system run folder."
    )
    p.add_argument("run_dir", help="the --out folder of a qcbrl system run")
    p.add_argument("--time", action="store_true", help="print how long writing it took")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    run_dir = Path(args.run_dir)
    if not (run_dir / "summary.json").is_file():
        print(f"qcbrl report: {run_dir}: no summary.json (not a run folder)", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        path = write_report(run_dir, system_eopra())
    except (OSError, ValueError, sqlite3.DatabaseError) as exc:
        print(f"qcbrl report: {run_dir}: {exc}", file=sys.stderr)
        return 2
    took = time.perf_counter() - t0
    print(f"written: {path}" + (f" in {took:.2f} s" if args.time else ""))
    return 0


def system_eopra() -> EopraConfig:
    """The EOPRA configuration the reasoner uses (qcbrl_core/data/qcbrl.yaml, as its default)."""
    from qcbrl_core.config import load_config

    return load_config().eopra
