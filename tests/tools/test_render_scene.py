"""``qcbrl render scene``: the live view's scene at the sample bag's decision, drawn to PNG."""

from __future__ import annotations

from pathlib import Path

from qcbrl_tools import render_scene

SAMPLE = Path(__file__).resolve().parents[2] / "bags" / "humanoid_1v2_episode"


def test_sample_bag_scene_is_drawn(tmp_path, capsys):
    out = tmp_path / "scene.png"
    assert render_scene.main([str(SAMPLE), str(out)]) == 0
    assert out.read_bytes().startswith(b"\x89PNG") and out.stat().st_size > 20_000
    assert f"written: {out}" in capsys.readouterr().out


def test_a_missing_bag_is_one_line_and_exit_status_2(tmp_path, capsys):
    assert render_scene.main([str(tmp_path / "none"), str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qcbrl render scene: ") and err.count("\n") == 1
    assert not (tmp_path / "x.png").exists()
