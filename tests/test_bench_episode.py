"""The side-by-side episode benchmark runs each episode on the other checkout's code and then on
this one, in fresh processes, and reports what each code did."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import sim
from sim.experiments import bench
from vsl.errors import VslError

ROOT = Path(sim.__file__).resolve().parents[1]


def test_a_folder_that_is_not_a_checkout_is_refused(tmp_path):
    with pytest.raises(VslError, match="not a checkout"):
        bench.episode(against=tmp_path, say=lambda line: None)
    with pytest.raises(VslError, match="no such folder"):
        bench.episode(against=tmp_path / "missing", say=lambda line: None)


@pytest.mark.slow
def test_each_episode_runs_on_the_other_checkout_and_then_on_this_one(tmp_path):
    other = tmp_path / "before"
    for package in ("vsl", "symbolic", "sim", "pddl_templates"):
        shutil.copytree(ROOT / package, other / package, ignore=shutil.ignore_patterns("__pycache__"))
    lines: list[str] = []
    result = bench.episode("alphabet-ordering", modes=("direct",), against=other, say=lines.append)
    before, here = result["runs"]
    assert before["against"] and not here["against"]
    assert Path(before["code"]).resolve().is_relative_to(other.resolve())
    assert not Path(here["code"]).resolve().is_relative_to(other.resolve())
    # the same code in both places does the same episode
    assert before["success"] and here["success"] and before["steps"] == here["steps"] == 4
    assert before["counts"]["physics steps"] == here["counts"]["physics steps"]
    summary = result["summary"]["direct"]
    assert summary["speedup"] == pytest.approx(summary["against_s"] / summary["this_s"])
    assert lines[-1].startswith("alphabet-ordering seed 0 direct: median")
