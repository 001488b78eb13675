"""``qcbrl experiment hfo`` end to end on a tiny run: files, columns, qcbrl+ beside the paper."""

import json

import pytest

from qcbrl_tools.experiments import hfo as experiment
from qcbrl_tools.experiments import hfo_tables

# Every test here runs the humanoid/system simulation (or shares a module fixture that does).
pytestmark = pytest.mark.slow


def _run(tmp_path, name, methods):
    return experiment.run(
        "1v1", methods, trials=2, episodes=15, out=tmp_path / name, seed=5, jobs=1, progress=False
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hfo")
    return tmp, _run(tmp, "with", ["qcbrl", "rl", "qcbrl+"]), _run(tmp, "without", ["qcbrl", "rl"])


def test_summary_has_every_column_and_the_tests(runs):
    tmp, with_plus, _ = runs
    for m in ("qcbrl", "rl", "qcbrl+"):
        cols = with_plus["methods"][m]
        for c in experiment.COLUMNS:
            if c == "cases" and m == "rl":
                assert cols[c] is None
            else:
                assert set(cols[c]) == {"mean", "std"}, (m, c)
        assert 1 <= cols["problems_visited"]["mean"] <= with_plus["problem_space_size"]
        assert cols["duration"]["mean"] >= 1 and cols["seconds"]["mean"] > 0
    assert "ours" in with_plus["tests"] and set(with_plus["tests"]["ours"]["means"]) == {
        "qcbrl+",
        "qcbrl",
        "rl",
    }
    stored = json.loads((tmp / "with" / "summary.json").read_text())
    assert stored["methods"]["qcbrl+"]["goals"] == with_plus["methods"]["qcbrl+"]["goals"]
    table = (tmp / "with" / "tables.md").read_text()
    assert "QCBRL+ (ours)" in table and "*paper QCBRL*" in table and "| 853.90 |" in table
    assert (tmp / "with" / "trials" / "qcbrl_plus_trial00.csv").is_file()
    assert (tmp / "with" / "hfo_1v1_methods.png").is_file()


def test_adding_qcbrl_plus_changes_no_other_method(runs):
    _, with_plus, without = runs
    for m in ("qcbrl", "rl"):
        assert with_plus["methods"][m] == without["methods"][m]


def test_the_tables_module_prints_a_stored_summary(runs, capsys):
    tmp, _, _ = runs
    assert hfo_tables.main([str(tmp / "with" / "summary.json")]) == 0
    assert "### HFO 1v1" in capsys.readouterr().out
    assert hfo_tables.main([str(tmp / "missing.json")]) == 2
    assert "missing.json" in capsys.readouterr().err
