"""Every command of the README's tour works as written (slow: it records, learns, plans and runs
episodes). The study of the last step is started as written and interrupted once it has said what
it will run; `vsl report` then reads the folder it left."""

import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def tour_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    tour = text.split("## A five-minute tour", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```bash\n(.*?)```", tour, re.S)
    return [line for block in blocks for line in block.splitlines() if line.strip() and not line.startswith("#")]


def vsl(line: str, cwd: Path, **kw) -> subprocess.CompletedProcess:
    args = shlex.split(line)
    assert args[0] == "vsl"
    return subprocess.run([sys.executable, "-m", "vsl", *args[1:]], cwd=cwd, capture_output=True, text=True, **kw)


def test_the_tour_lists_the_verbs_in_order():
    verbs = [shlex.split(c)[1] for c in tour_commands()]
    assert verbs == ["demo", "learn", "pddl", "plan", "run", "run", "compare", "report"]


@pytest.mark.slow
def test_every_command_of_the_tour_works_as_written(tmp_path):
    *steps, compare, report = tour_commands()
    for line in steps:
        r = vsl(line, tmp_path, timeout=1800)
        assert "Traceback" not in r.stderr, (line, r.stderr[-2000:])
        if " run " in f" {line} ":
            assert r.returncode in (0, 3), (line, r.stderr[-2000:])  # a run may fail; it must end as a verdict
            assert r.stdout.rstrip().splitlines()[-1].startswith(("SUCCESS", "FAILURE: ")), r.stdout[-2000:]
        else:
            assert r.returncode == 0, (line, r.stderr[-2000:])
    assert (tmp_path / "hanoi-learned" / "learned.json").is_file()
    assert (tmp_path / "hanoi-pddl" / "domain.pddl").is_file() and (tmp_path / "hanoi-pictures").is_dir()
    args = shlex.split(compare)
    child = subprocess.Popen([sys.executable, "-m", "vsl", *args[1:]], cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    banner = child.stderr.readline()
    assert banner.startswith("vsl compare: 720 episodes"), banner  # 9 tasks x 2 modes x 2 variants x 20 seeds
    deadline = time.monotonic() + 600
    while not (tmp_path / "study" / "episodes.jsonl").is_file() or \
            not (tmp_path / "study" / "episodes.jsonl").read_text().strip():
        assert time.monotonic() < deadline and child.poll() is None
        time.sleep(2)
    child.send_signal(signal.SIGINT)
    rest = child.communicate(timeout=120)[1]
    assert child.returncode == 130 and "--resume" in rest, rest
    r = vsl(report, tmp_path, timeout=600)
    assert r.returncode == 0 and "| alphabet-ordering |" in r.stdout, r.stderr[-2000:]
