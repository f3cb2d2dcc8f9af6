"""A study that streams, stops and resumes: episodes.jsonl, the episode key, Ctrl-C, the
backends (local processes and Ray) giving the same episodes, and `vsl report`."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from sim.experiments.backends import StudyInterrupted, usable_cores
from sim.experiments.journal import EpisodeLog, read_episodes, read_manifest
from sim.experiments.study import Job, check_out, compare, study_from_folder
from vsl.errors import VslError


def record(key, **extra):
    return {"key": key, "task": "roof-placement", "mode": "direct", "seed": 0, "variant": "standard",
            "success": True, "operations": [], "timings": {"wall_s": 1.0}, "reproduction": {}, **extra}


def test_a_partial_last_line_is_skipped_and_the_next_episode_starts_its_own_line(tmp_path):
    with EpisodeLog(tmp_path) as log:
        log.append(record("a"))
        log.append(record("b"))
    with open(tmp_path / "episodes.jsonl", "a") as f:
        f.write('{"key": "c", "task": "roof-pl')  # what a crash in the middle of a write leaves
    assert [e["key"] for e in read_episodes(tmp_path)] == ["a", "b"]
    with EpisodeLog(tmp_path) as log:
        log.append(record("d"))
        log.append(record("a", success=False))  # the same episode again: the later one counts
    episodes = read_episodes(tmp_path)
    assert [e["key"] for e in episodes] == ["b", "d", "a"] and episodes[-1]["success"] is False


def test_the_key_changes_with_everything_that_decides_an_episode():
    base = Job("t", "t.toml", "name = 't'", "symbolic", 3, "standard", "fast-downward", {"a": 1})
    others = [Job("t", "t.toml", "name = 'u'", "symbolic", 3, "standard", "fast-downward", {"a": 1}),
              Job("t", "t.toml", "name = 't'", "direct", 3, "standard", "fast-downward", {"a": 1}),
              Job("t", "t.toml", "name = 't'", "symbolic", 4, "standard", "fast-downward", {"a": 1}),
              Job("t", "t.toml", "name = 't'", "symbolic", 3, "noise", "fast-downward", {"a": 1}),
              Job("t", "t.toml", "name = 't'", "symbolic", 3, "standard", "pyperplan", {"a": 1}),
              Job("t", "t.toml", "name = 't'", "symbolic", 3, "standard", "fast-downward", {"a": 2})]
    assert len({base.key, *(o.key for o in others)}) == 7
    # where the file was given from does not matter, only its text
    assert Job("t", "elsewhere/t.toml", "name = 't'", "symbolic", 3, "standard", "fast-downward", {"a": 1}).key == base.key


class FakeBackend:
    """Runs no simulator: each job's record at once; Ctrl-C after ``stop_after`` jobs."""

    name, workers = "fake", 1

    def __init__(self, stop_after=None):
        self.stop_after, self.ran = stop_after, []

    def run(self, fn, items, on_done):
        for k, job in enumerate(items):
            if self.stop_after is not None and k == self.stop_after:
                raise StudyInterrupted("interrupted")
            self.ran.append(job)
            on_done(k, {**record(job.key), "task": job.task, "mode": job.mode, "seed": job.seed,
                        "variant": job.variant, "success": job.seed % 2 == 0})


def test_an_interrupted_study_keeps_what_finished_and_resume_runs_only_the_rest(tmp_path):
    out = tmp_path / "study"
    with pytest.raises(StudyInterrupted, match=r"3 of 8 episodes are in .*episodes.jsonl; .* --resume"):
        compare("roof-placement", 4, backend=FakeBackend(stop_after=3), out=out)
    assert len(read_episodes(out)) == 3 and read_manifest(out)["seeds"] == 4
    with pytest.raises(VslError, match="already holds episodes of a study: add --resume"):
        check_out(out, resume=False)
    again = FakeBackend()
    study = compare("roof-placement", 4, backend=again, out=out, resume=True)
    assert len(again.ran) == 5 and study["resumed"] == 3
    assert [(e["seed"], e["mode"]) for e in study["episodes"]] == [(s, m) for s in range(4) for m in ("symbolic", "direct")]
    whole = compare("roof-placement", 4, backend=FakeBackend(), out=tmp_path / "whole")
    assert study["summary"] == whole["summary"]
    # the folder alone gives the same study (what vsl report reads)
    assert study_from_folder(out)["summary"] == whole["summary"]
    # resumed with nothing left to do: nothing runs
    idle = FakeBackend()
    compare("roof-placement", 4, backend=idle, out=out, resume=True)
    assert idle.ran == []


def test_a_folder_without_a_study_is_refused(tmp_path):
    with pytest.raises(VslError, match="no study.json"):
        study_from_folder(tmp_path)
    (tmp_path / "study.json").write_text("[1, 2")
    with pytest.raises(VslError, match="not a study manifest"):
        study_from_folder(tmp_path)


def test_the_default_worker_count_is_the_cores_this_process_may_use():
    assert usable_cores() == len(os.sched_getaffinity(0))


# ============================================================================ real episodes

SMALL = ["roof-placement", "--seeds", "1", "--no-pictures"]


def vsl(*args, **kw):
    return subprocess.run([sys.executable, "-m", "vsl", *args], capture_output=True, text=True, **kw)


def same_episodes(a, b):
    def essence(e):
        return (e["task"], e["mode"], e["seed"], e["variant"], e["planner"], e["success"],
                [(o.get("label"), o.get("succeeded"), o.get("believed"),
                  [round(1000 * o["command"][k][c]) for k in ("pick", "place") for c in ("x", "y", "z")]
                  if o.get("command") else None) for o in e["operations"]],
                [(p.get("status"), p.get("actions")) for p in (e.get("reproduction") or {}).get("plans") or []])
    return sorted(map(essence, a)) == sorted(map(essence, b))


@pytest.fixture(scope="module")
def pool_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("pool") / "study"
    r = vsl("compare", *SMALL, "--out", str(out))
    assert r.returncode == 0, r.stderr
    return read_episodes(out)


def descendants(pid):
    """The processes of the study's session, and the workers it started (in groups of their own)."""
    out = subprocess.run(["ps", "-e", "-o", "pid=,ppid=,sid=,args="], capture_output=True, text=True).stdout
    rows = [line.split(None, 3) for line in out.splitlines() if line.strip()]
    return [r[3] for r in rows if pid in (int(r[1]), int(r[2])) and int(r[0]) != pid
            and not r[3].endswith("<defunct>")]  # ended, waiting for the system to reap it


def test_ctrl_c_stops_the_study_at_once_keeps_what_finished_and_resume_finishes_it(tmp_path, pool_study):
    out = tmp_path / "study"
    # its own session, with Ctrl-C's signal handled as in a terminal
    proc = subprocess.Popen([sys.executable, "-c", "import os, signal, sys; signal.signal(signal.SIGINT, "
                             "signal.default_int_handler); os.setsid(); from vsl.cli.main import main; sys.exit(main(sys.argv[1:]))",
                             "compare", *SMALL, "--workers", "1", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not read_episodes(out) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert read_episodes(out), "no episode finished"
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 5.0 and proc.returncode == 130, err
    time.sleep(0.5)
    assert descendants(proc.pid) == []  # no worker, no planner left behind
    assert "1 of 2 episodes are in" in err and "--resume" in err.splitlines()[-1]
    assert "vsl: interrupted: 1 of 2" in err  # a Ctrl-C is said as one
    r = vsl("compare", *SMALL, "--out", str(out), "--resume")
    assert r.returncode == 0, r.stderr
    assert "resuming: 1 of 2 episodes already in" in r.stderr
    assert same_episodes(read_episodes(out), pool_study)
    # the tables again, from the folder alone
    r = vsl("report", str(out), "--json", "-")
    assert r.returncode == 0 and len(json.loads(r.stdout)["episodes"]) == 2


def test_a_local_ray_gives_the_episodes_of_the_process_pool(tmp_path, pool_study):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    r = vsl("compare", *SMALL, "--backend", "ray", "--workers", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "on 2 Ray workers on a local Ray" in r.stderr
    assert same_episodes(read_episodes(out), pool_study)
    assert {e["key"] for e in read_episodes(out)} == {e["key"] for e in pool_study}
