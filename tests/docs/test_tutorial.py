"""docs/howto/tutorial_own_domain.md runs: its ```python blocks, in order, in one namespace."""

import re
import warnings
from pathlib import Path

TUTORIAL = Path(__file__).resolve().parents[2] / "docs" / "howto" / "tutorial_own_domain.md"


def python_blocks(text: str) -> list[str]:
    """The fenced ```python blocks of a markdown text."""
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_tutorial_runs(capsys):
    blocks = python_blocks(TUTORIAL.read_text(encoding="utf-8"))
    assert len(blocks) >= 6
    namespace: dict[str, object] = {"__name__": "tutorial"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # check_env: "no spec to test render modes"
        for i, block in enumerate(blocks):
            exec(compile(block, f"{TUTORIAL.name} block {i + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "greedy episode: success True" in out
    assert "->" in out  # the cases, read as rules
