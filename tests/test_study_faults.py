"""Faults during a study, on the installed ``vsl`` in a session of its own: a second study on the
folder while the first holds its lock (refused in one line; a killed study leaves no stale lock),
SIGKILL and SIGTERM mid-study then ``--resume`` (the same episodes as an uninterrupted study, no
process left behind), a broken line in the middle of ``episodes.jsonl`` (skipped by ``vsl
report``, run again by ``--resume``), and a full disk under ``vsl compare --out``.

``python -m pytest -m slow tests/test_study_faults.py -s`` prints the figures."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from faults import VSL, on_small_disk, refused, vsl
from sim.experiments.journal import read_episodes

pytestmark = pytest.mark.slow
STUDY = ["compare", "roof-placement", "--seeds", "1", "--no-pictures", "--workers", "1"]  # 2 episodes


def start(out: Path, *extra: str) -> subprocess.Popen:
    """The study in a session of its own (as from a terminal), its output to files beside ``out``."""
    return subprocess.Popen([VSL, *STUDY, "--out", str(out), *extra], stdout=open(f"{out}.out", "wb"),
                            stderr=open(f"{out}.err", "wb"), stdin=subprocess.DEVNULL, start_new_session=True)


def wait_for_episodes(out: Path, n: int, proc: subprocess.Popen, timeout: float = 600) -> None:
    deadline = time.monotonic() + timeout
    while len(read_episodes(out)) < n:
        assert proc.poll() is None, Path(f"{out}.err").read_text()[-2000:]
        assert time.monotonic() < deadline, "no episode finished in time"
        time.sleep(0.2)


def session(pid: int) -> list[str]:
    """The processes left of the study's session (workers, planners), not ended ones."""
    out = subprocess.run(["ps", "-e", "-o", "pid=,ppid=,sid=,stat=,args="], capture_output=True, text=True).stdout
    rows = [line.split(None, 4) for line in out.splitlines() if line.strip()]
    return [r[4] for r in rows if pid in (int(r[1]), int(r[2])) and int(r[0]) != pid and not r[3].startswith("Z")]


def essence(episodes: list[dict]) -> list:
    """What an episode decided: per step what was commanded (to the millimetre) and how it ended."""
    def one(e):
        return (e["key"], e["success"], [(o.get("label"), o.get("succeeded"), o.get("believed"),
                                          [round(1000 * o["command"][k][c]) for k in ("pick", "place")
                                           for c in ("x", "y", "z")] if o.get("command") else None)
                                         for o in e["operations"]])
    return sorted(map(one, episodes))


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The study run once, uninterrupted."""
    out = tmp_path_factory.mktemp("whole") / "study"
    r = vsl(*STUDY, "--out", out)
    assert r.returncode == 0, r.stderr[-2000:]
    episodes = read_episodes(out)
    assert len(episodes) == 2
    return episodes


def lines(out: Path) -> list[str]:
    return (out / "episodes.jsonl").read_text().splitlines()


@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM"])
def test_a_study_stopped_mid_way_then_resumed_equals_one_run_whole(tmp_path, whole, how):
    out = tmp_path / "study"
    proc = start(out)
    wait_for_episodes(out, 1, proc)
    t0 = time.monotonic()
    os.kill(proc.pid, getattr(signal, how))
    proc.wait(timeout=60)
    stopped = time.monotonic() - t0
    time.sleep(1.0)  # what the kernel ends with the study (PR_SET_PDEATHSIG) has ended by now
    left = session(proc.pid)
    kept = len(read_episodes(out))
    err = Path(f"{out}.err").read_text()
    print(f"\n{how}: stopped in {stopped:.2f} s (exit {proc.returncode}), {len(left)} processes left, "
          f"{kept} of 2 episodes kept")
    assert left == [], left
    assert kept == 1 and "Traceback" not in err
    if how == "SIGTERM":
        assert proc.returncode == 143 and stopped < 10.0, (proc.returncode, stopped, err[-1000:])
        assert "1 of 2 episodes are in" in err and "--resume" in err.splitlines()[-1]
        assert "vsl: terminated: 1 of 2" in err  # a SIGTERM is said as one, not as a Ctrl-C
    else:
        assert proc.returncode == -signal.SIGKILL
    r = vsl(*STUDY, "--out", out, "--resume")
    assert r.returncode == 0, r.stderr[-2000:]
    assert b"resuming: 1 of 2 episodes already in" in r.stderr
    resumed = read_episodes(out)
    equal = essence(resumed) == essence(whole)
    print(f"{how}: resumed, {len(resumed)} episodes, equal to the uninterrupted study: {equal}")
    assert equal and len(lines(out)) == 2


def test_a_second_study_on_a_folder_is_refused_while_the_first_holds_its_lock(tmp_path, whole):
    out = tmp_path / "study"
    first = start(out)
    deadline = time.monotonic() + 120
    while not (out / "study.lock").exists() or not (out / "study.json").exists():
        assert first.poll() is None and time.monotonic() < deadline, Path(f"{out}.err").read_text()[-2000:]
        time.sleep(0.1)
    t0 = time.monotonic()
    second = vsl(*STUDY, "--out", out, "--resume")
    line = refused(second, 1, "a study is running in this folder")
    print(f"\nsecond study refused in {time.monotonic() - t0:.1f} s: {line}")
    assert f"pid {first.pid}" in line
    report = vsl("report", out, "--json", tmp_path / "peek.json")  # reading a running study is allowed
    assert report.returncode in (0, 1) and b"Traceback" not in report.stderr
    wait_for_episodes(out, 1, first)
    first.send_signal(signal.SIGKILL)  # killed while holding the lock
    first.wait(timeout=60)
    time.sleep(1.0)
    assert session(first.pid) == []
    r = vsl(*STUDY, "--out", out, "--resume")  # no stale lock: the kernel let it go
    assert r.returncode == 0, r.stderr[-2000:]
    keys = [json.loads(line)["key"] for line in lines(out) if line.strip()]
    print(f"after the killed study and a resume: {len(keys)} lines for {len(set(keys))} episodes")
    assert len(keys) == len(set(keys)) == 2
    assert essence(read_episodes(out)) == essence(whole)


def test_a_broken_line_in_the_middle_is_skipped_by_report_and_run_again_by_resume(tmp_path, whole):
    out = tmp_path / "study"
    r = vsl(*STUDY, "--out", out)
    assert r.returncode == 0, r.stderr[-2000:]
    first, second = lines(out)
    (out / "episodes.jsonl").write_text(first[: len(first) // 2] + "\n" + second + "\n")  # the first cut in half
    r = vsl("report", out, "--json", "-")
    assert r.returncode == 0, r.stderr[-2000:]
    assert len(json.loads(r.stdout)["episodes"]) == 1 and b"1 episodes in" in r.stderr
    r = vsl(*STUDY, "--out", out, "--resume")
    assert r.returncode == 0, r.stderr[-2000:]
    assert b"resuming: 1 of 2 episodes already in" in r.stderr
    episodes = read_episodes(out)
    print(f"\na broken line: report read {1} episode, resume ran 1, {len(episodes)} episodes, equal: "
          f"{essence(episodes) == essence(whole)}")
    assert essence(episodes) == essence(whole)


@pytest.mark.parametrize("size", ["12k", "24k"])  # full at the first episode's line, or at the tables
def test_a_full_disk_under_compare_out(tmp_path, size):
    mount = tmp_path / "disk"
    r = on_small_disk(mount, [*STUDY, "--modes", "direct", "--out", mount / "study"], size=size)
    lines_ = r["stderr"].strip().splitlines()
    print(f"\nfull disk under compare --out: exit {r['rc']}: {lines_[-1]}")
    assert r["rc"] == 1 and "Traceback" not in r["stderr"] and lines_[-1].startswith("vsl: error: ")
    assert sum(line.startswith("vsl: error: ") for line in lines_) == 1
    assert "no space left on the disk" in lines_[-1]
    assert not [n for n in r["files"] if n.split("/")[-1].startswith(".")], r["files"]
