"""The tune and bench commands on a few rendered frames."""

from __future__ import annotations

import json
from pathlib import Path

import cv2

from qcbrl_tools.benches import perception as bench
from qcbrl_tools.perception import tune


def test_tune_writes_mask_sheets(tmp_path: Path, capsys) -> None:
    args = ["--render", "--scene", "synthetic", "--frames", "2", "--seed", "3"]
    assert tune.main([*args, "--out", str(tmp_path)]) == 0
    pages = sorted(tmp_path.glob("frame_*.png"))
    assert len(pages) == 2
    page = cv2.imread(str(pages[0]))
    assert page.shape == (720, 1278, 3)  # 426 x 240: image + 4 classes x (raw, cleaned), 3 a row
    assert "wrote 2 PNG(s)" in capsys.readouterr().out


def test_tune_reports_bad_input(tmp_path: Path, capsys) -> None:
    assert tune.main(["--bag", str(tmp_path / "missing"), "--out", str(tmp_path)]) == 2
    assert "no such file or folder" in capsys.readouterr().err


def test_tune_reads_the_sample_bag_and_refuses_a_file_that_is_not_one(tmp_path, capsys) -> None:
    sample = Path(__file__).resolve().parents[2] / "bags" / "humanoid_1v2_episode"
    assert tune.main(["--bag", str(sample), "--frames", "2", "--out", str(tmp_path / "a")]) == 0
    assert len(list((tmp_path / "a").glob("frame_*.png"))) == 2
    not_a_bag = tmp_path / "notes.txt"
    not_a_bag.write_text("not a bag\n")
    assert tune.main(["--bag", str(not_a_bag), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert f"cannot read bag {not_a_bag}" in err and "Traceback" not in err, err


def test_bench_json_keys(capsys) -> None:
    args = ["--scene", "synthetic", "--frames", "4", "--seed", "5", "--json"]
    assert bench.main([*args, "--condition", "clean", "--condition", "noise"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["frame_size"] == [426, 240] and result["ms_per_frame_median"] > 0
    assert set(result["conditions"]) == {"clean", "noise"}
    for figures in result["conditions"].values():
        for key in (
            "ball_found_rate",
            "ball_distance_rel_err_median",
            "bearing_err_median_deg",
            "goalpost_recall",
            "false_ball_rate",
            "ball_found_rate_edge_cut",
            "ball_found_rate_occluded",
        ):
            assert key in figures
        assert figures["frames"] == 4 and 0.0 <= figures["false_detection_rate"] <= 1.0


def test_tune_fits_the_colours_of_rendered_frames(tmp_path: Path, capsys) -> None:
    from qcbrl_perception.config import load_config

    args = ["--render", "--scene", "synthetic", "--frames", "6", "--seed", "1", "--fit"]
    assert tune.main([*args, "--condition", "white_balance_warm", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "field reference colour" in out and "perception_fitted.yaml" in out
    fitted = load_config(tmp_path / "perception_fitted.yaml")
    clean = load_config()
    # the warm frames' field is redder and less blue than the configured reference
    assert fitted.colour.field_rgb[0] > clean.colour.field_rgb[0]
    assert fitted.colour.field_rgb[2] < clean.colour.field_rgb[2]
    ball = fitted.colours["ball"].hsv
    assert ball.h_min <= 15 <= ball.h_max  # the rendered ball's hue
    assert len(list(tmp_path.glob("frame_*.png"))) == 6


def test_tune_reads_a_folder_of_frames(tmp_path: Path, capsys) -> None:
    from qcbrl_tools.perception.synthetic_scene import Layout, SyntheticScene

    with SyntheticScene(426, 240) as scene:
        # the camera where the configured mount puts it (a folder of frames has no pose)
        layout = Layout((1.0, 0.0), 0.0, camera_height=0.43, camera_pitch=0.452, ball=(2.2, 0.1))
        frame = scene.render(layout)
    folder = tmp_path / "frames"
    folder.mkdir()
    cv2.imwrite(str(folder / "a.png"), cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR))
    assert tune.main(["--images", str(folder), "--out", str(tmp_path / "out")]) == 0
    assert "1 ball" in capsys.readouterr().out
    assert tune.main(["--images", str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
