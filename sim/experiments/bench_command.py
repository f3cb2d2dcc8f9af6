"""``vsl plan`` as a user meets it: the whole command, a fresh process each time, on Tower of Hanoi
files, beside the same command on another checkout of the code and beside the pyperplan command.

``vsl bench command [--against DIR] [--repeats N] [--disks N]`` writes the Hanoi domain and
problem once (:func:`sim.experiments.bench_planning.hanoi_model`), then runs in turn, ``repeats``
times, so that all three see the same load on the machine:

* ``python -m vsl plan DOMAIN PROBLEM --planner P`` on this code;
* the same on the checkout at ``--against`` (its own ``vsl`` package first on the path);
* ``pyperplan DOMAIN PROBLEM`` (breadth-first search, its default), where it is installed.

Each run's wall time and CPU time (user + system of the child) is taken; the summary gives their
medians and the ratio of the medians. Every run must find a plan: one that does not is an error.
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from vsl.errors import VslError

Say = Callable[[str], None]


def _timed(cmd: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, str]:
    """Wall and CPU seconds of one run of ``cmd`` (a fresh process), and what it printed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if out.returncode:
        raise VslError(f"{' '.join(cmd[:4])} ... failed (exit {out.returncode}): "
                       f"{(out.stderr.strip().splitlines() or ['no message'])[-1]}")
    return wall, cpu, out.stdout


def _checkout(against: Path) -> Path:
    if not (against / "vsl" / "cli").is_dir() or not (against / "symbolic").is_dir():
        raise VslError(f"--against {against}: not a checkout of this code (no vsl/cli and symbolic in it)")
    return against.resolve()


def run(against: Path | None = None, repeats: int = 5, disks: int = 3, planner: str = "fast-downward",
        say: Say = print) -> dict:
    """Time the three commands on the Hanoi files of ``disks`` disks (see the module docstring)."""
    from sim.experiments.bench_planning import hanoi_model
    from symbolic.pddl import write_pddl

    code = _checkout(Path(against)) if against is not None else None
    pyperplan = shutil.which("pyperplan") or (str(Path(sys.executable).with_name("pyperplan"))
                                              if Path(sys.executable).with_name("pyperplan").exists() else None)
    with tempfile.TemporaryDirectory(prefix="vsl-bench-command.") as tmp:
        folder = Path(tmp)
        domain, problem = hanoi_model(disks)
        d, p = write_pddl(folder, domain, problem)
        plan = [sys.executable, "-m", "vsl", "plan", str(d), str(p), "--planner", planner]
        here = str(Path(__file__).resolve().parents[2])
        commands: dict[str, tuple[list[str], dict[str, str]]] = {
            "vsl plan (this code)": (plan, {**os.environ, "PYTHONPATH": here})}
        if code is not None:
            commands[f"vsl plan ({code.name})"] = (plan, {**os.environ, "PYTHONPATH": str(code)})
        if pyperplan is not None:
            commands["pyperplan"] = ([pyperplan, str(d), str(p)], dict(os.environ))
        times: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
        for k in range(repeats):
            for name, (cmd, env) in commands.items():
                wall, cpu, _ = _timed(cmd, folder, env)
                times[name].append((wall, cpu))
                say(f"run {k + 1}/{repeats} {name}: {wall:.2f} s wall, {cpu:.2f} s CPU")
    summary = {name: {"wall_s": statistics.median(w for w, _ in t), "cpu_s": statistics.median(c for _, c in t),
                      "runs": [{"wall_s": w, "cpu_s": c} for w, c in t]} for name, t in times.items()}
    ours = summary["vsl plan (this code)"]
    for name, s in summary.items():
        ratio = "" if s is ours else (f"; {s['wall_s'] / ours['wall_s']:.2f}x this code's wall time, "
                                      f"{s['cpu_s'] / max(ours['cpu_s'], 1e-9):.2f}x its CPU")
        say(f"{name}: median {s['wall_s']:.2f} s wall, {s['cpu_s']:.2f} s CPU over {repeats} runs{ratio}")
    if pyperplan is None:
        say("pyperplan: not installed, left out")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    say(f"Hanoi with {disks} disks, planner {planner}; load average {load:.1f} on {os.cpu_count()} cores")
    return {"disks": disks, "planner": planner, "repeats": repeats, "load": load, "commands": summary}


__all__ = ["run"]
