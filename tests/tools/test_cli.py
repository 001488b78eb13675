"""The ``qcbrl`` command itself: command groups, closed pipes, every registered command loads."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

from qcbrl_core import cli

ROOT = Path(__file__).resolve().parents[2]
SAMPLE_BAG = ROOT / "bags" / "humanoid_1v2_episode"
BAG_SUBCOMMANDS = ("qcbrl bag info", "qcbrl bag play", "qcbrl bag record", "qcbrl bag replay")


def _qcbrl(*args: str, stdout: int | None = subprocess.PIPE) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "qcbrl_core.cli", *args],
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.mark.parametrize("args", [["bag"], ["bag", "--help"], ["bag", "-h"]])
def test_a_group_name_lists_its_subcommands(args, capsys):
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: qcbrl bag SUBCOMMAND")
    for command in BAG_SUBCOMMANDS:
        assert f"\n  {command} " in out, command
    assert "unknown command" not in out


def test_an_unknown_subcommand_of_a_group_names_it(capsys):
    assert cli.main(["bag", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qcbrl: unknown command 'bag nosuch'")
    assert "qcbrl bag info" in err


def test_an_unknown_command_still_lists_all(capsys):
    assert cli.main(["nosuch"]) == 2
    assert "qcbrl bag info" in capsys.readouterr().err


def test_every_registered_command_loads():
    """A subcommand whose module does not import (a stale import after a move) fails here."""
    broken = {}
    for ep in entry_points(group=cli.GROUP):
        try:
            assert callable(ep.load())
        except Exception as err:
            broken[ep.name] = f"{ep.value}: {err}"
    assert not broken


@pytest.mark.parametrize(
    "args", [["bag", "info", str(SAMPLE_BAG)], ["--help"], ["bag", "--help"]], ids=str
)
def test_output_into_a_closed_pipe_ends_quietly(args):
    """``qcbrl bag info X | head``: the reader is gone before the output; no traceback."""
    read_end, write_end = os.pipe()
    os.close(read_end)  # every write gets EPIPE, deterministically
    try:
        proc = _qcbrl(*args, stdout=write_end)
    finally:
        os.close(write_end)
    assert "Traceback" not in proc.stderr and "BrokenPipeError" not in proc.stderr, proc.stderr
    assert proc.returncode == cli.BROKEN_PIPE_STATUS == 141
