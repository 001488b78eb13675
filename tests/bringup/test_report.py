"""``qcbrl system``'s report page, loaded in a real headless browser (Debian's chromium over
its DevTools protocol): it renders without console errors, shows every section, and each of its
images (inline data URIs) decodes."""

from __future__ import annotations

import json
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup import report, system
from qcbrl_core.qualitative import DEFAULT_EOPRA

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no chromium here: scripts/bootstrap.sh installs Debian's chromium when run as root "
    "(apt-get install chromium chromium-driver); without root it cannot",
)
SECTIONS = ("summary", "learning-curve", "outcomes", "case-base", "camera-frames")


def load_in_chromium(page: Path, tmp: Path) -> tuple[dict, list[str]]:
    """Open ``page`` in headless chromium; returns (the page's state, console errors).

    The state: the ids of its sections, their headings, and per image whether it decoded.
    """
    from websockets.sync.client import connect

    profile = tmp / "chromium-profile"
    proc = subprocess.Popen(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--remote-debugging-port=0",
            f"--user-data-dir={profile}",
            "about:blank",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while not port_file.is_file() or not port_file.read_text().strip():
            assert proc.poll() is None and time.monotonic() < deadline, "chromium did not start"
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        url = next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")
        errors: list[str] = []
        with connect(url, max_size=None) as ws:
            ids = iter(range(1, 10_000))

            def call(method: str, **params) -> dict:
                mid = next(ids)
                ws.send(json.dumps({"id": mid, "method": method, "params": params}))
                while True:
                    msg = json.loads(ws.recv(timeout=30))
                    note(msg)
                    if msg.get("id") == mid:
                        return msg.get("result", {})

            loaded = []

            def note(msg: dict) -> None:
                method, p = msg.get("method"), msg.get("params", {})
                if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                    errors.append(json.dumps(p.get("args")))
                elif method == "Runtime.exceptionThrown":
                    errors.append(json.dumps(p.get("exceptionDetails")))
                elif method == "Log.entryAdded" and p["entry"]["level"] == "error":
                    errors.append(p["entry"]["text"])
                elif method == "Page.loadEventFired":
                    loaded.append(True)

            for domain in ("Runtime", "Log", "Page"):
                call(f"{domain}.enable")
            call("Page.navigate", url=page.resolve().as_uri())
            deadline = time.monotonic() + 30
            while not loaded:
                assert time.monotonic() < deadline, "the page did not load"
                note(json.loads(ws.recv(timeout=30)))
            state = call(
                "Runtime.evaluate",
                expression="""JSON.stringify({
                    sections: [...document.querySelectorAll('section')].map(s => s.id),
                    headings: [...document.querySelectorAll('section h2')].map(h => h.textContent),
                    images: [...document.images].map(i => ({alt: i.alt, ok: i.complete &&
                        i.naturalWidth > 0, src: i.src.slice(0, 22)})),
                    text: document.body.innerText})""",
                returnByValue=True,
            )
            time.sleep(0.3)  # late console messages
            call("Runtime.evaluate", expression="1")
        return json.loads(state["result"]["value"]), errors
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def run_system(out: Path, *argv: str) -> None:
    base = ["--domain-id", str(ros_domain_id()), "--out", str(out), "--quiet"]
    assert system.main([*base, *argv]) == 0
    assert (out / "report.html").is_file()


@needs_chromium
def test_report_of_a_run_with_cases_renders_in_chromium(tmp_path):
    out = tmp_path / "run"
    # 1v0: QCBRL scores and retains cases within four episodes (tests/nodes/test_system.py).
    run_system(out, "--scenario", "1v0", "--fidelity", "fast", "--episodes", "4", "--seed", "3")
    state, errors = load_in_chromium(out / "report.html", tmp_path)
    assert errors == []
    assert tuple(state["sections"]) == SECTIONS
    cases = report.read_cases(out / "case_base.sqlite")
    assert cases
    assert f"Case base: {len(cases)} cases" in state["headings"]
    pictures = [i for i in state["images"] if i["alt"].startswith("case ")]
    assert len(pictures) == len(cases) and all(i["ok"] for i in pictures)
    assert any(i["alt"] == "learning curve" and i["ok"] for i in state["images"])
    assert all(i["src"].startswith("data:image/png;base64") for i in state["images"])
    assert "4.4 ± 1.14" in state["text"]  # the paper's goals beside the run's
    assert "No head-camera frames" in state["text"]  # fast fidelity: no camera


@needs_chromium
@pytest.mark.slow
def test_report_of_a_humanoid_run_shows_camera_frames(tmp_path):
    out = tmp_path / "run"
    run_system(out, "--scenario", "1v2", "--episodes", "2", "--seed", "0", "--camera-rate", "0")
    index = json.loads((out / "frames" / "frames.json").read_text())
    assert len(index) == 2  # the first decision of each episode
    state, errors = load_in_chromium(out / "report.html", tmp_path)
    assert errors == []
    assert tuple(state["sections"]) == SECTIONS
    frames = [i for i in state["images"] if i["alt"].startswith("episode_")]
    assert [i["alt"] for i in frames] == [e["file"] for e in index]
    assert all(i["ok"] for i in frames)
    assert "posts" in state["text"] and "robots detected" in state["text"]


def test_case_pictures_draw_the_problems_regions():
    """Two problems that differ only in the goal's relation give different pictures; the
    report writes no image but data URIs."""
    a = report.case_picture((4, 3, 5), DEFAULT_EOPRA)
    b = report.case_picture((10, 3, 5), DEFAULT_EOPRA)
    assert a.startswith(b"\x89PNG") and b.startswith(b"\x89PNG") and a != b
    assert report.png_uri(a).startswith("data:image/png;base64,")


def test_report_command_rewrites_a_run_folder(tmp_path, capsys):
    assert report.main([str(tmp_path)]) == 2
    assert "no summary.json" in capsys.readouterr().err
    (tmp_path / "summary.json").write_text(json.dumps({"episodes": 0, "method": "qcbrl"}))
    assert report.main([str(tmp_path), "--time"]) == 0
    assert "report.html in" in capsys.readouterr().out
    page = (tmp_path / "report.html").read_text()
    assert all(f'<section id="{s}">' in page for s in SECTIONS)
    assert "http://" not in page and "https://" not in page
