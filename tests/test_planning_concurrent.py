"""Planners run side by side in one working directory, as a study's workers do, each plan
its own: Fast Downward's translator writes its output (``output.sas``) to the working
directory unless told otherwise, so two runs there read each other's tasks."""

from __future__ import annotations

import multiprocessing as mp
import os

from sim.experiments.bench_planning import hanoi_model


def _plan_many(disks: int, times: int, folder: str, out) -> None:
    os.chdir(folder)
    from symbolic.planning import plan

    domain, problem = hanoi_model(disks)
    results = []
    try:
        for _ in range(times):
            r = plan((domain, problem), "fast-downward-opt", 60.0)
            results.append((r.status.name, r.length, r.message[:200]))
    except Exception as e:  # a plan of the other's problem may name what this one has not
        results.append(("RAISED", 0, repr(e)[:200]))
    out.put((disks, results))


def test_two_processes_planning_in_one_folder_each_get_their_own_plans(tmp_path):
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    jobs = [ctx.Process(target=_plan_many, args=(disks, 12, str(tmp_path), out)) for disks in (2, 3)]
    for j in jobs:
        j.start()
    got = dict(out.get(timeout=300) for _ in jobs)
    for j in jobs:
        j.join(timeout=60)
    for disks, results in got.items():
        want = 2 ** disks - 1  # the optimal number of moves
        wrong = [r for r in results if r[:2] != ("SOLVED", want)]
        assert not wrong, f"{disks} disks: {len(wrong)} of {len(results)} plans were not their own: {wrong[:2]}"
    assert not list(tmp_path.iterdir())  # and nothing left in the folder
