"""``vsl bench command``: the whole ``vsl plan`` command timed in fresh processes, beside pyperplan's."""

import pytest

from sim.experiments.bench_command import run
from vsl.errors import VslError


def test_the_command_is_timed_and_must_plan(tmp_path):
    said = []
    result = run(repeats=1, disks=3, say=said.append)
    ours = result["commands"]["vsl plan (this code)"]
    assert len(ours["runs"]) == 1 and 0 < ours["wall_s"] < 60 and ours["cpu_s"] > 0
    assert any(line.startswith("vsl plan (this code): median") for line in said)
    if "pyperplan" in result["commands"]:
        assert "x this code's wall time" in next(line for line in said if line.startswith("pyperplan: median"))


def test_a_folder_that_is_not_a_checkout_is_refused(tmp_path):
    with pytest.raises(VslError, match="not a checkout of this code"):
        run(against=tmp_path, repeats=1)
