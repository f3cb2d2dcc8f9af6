"""Running the sweep's cases (:mod:`sweep`) and judging each: the fixtures they read, the worker
processes that run them (:mod:`sweep_child`), signals sent to real ``vsl`` processes, and the
table of outcomes per class and verb."""

from __future__ import annotations

import hashlib
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

from sweep import Case, Fixtures

HERE = Path(__file__).resolve().parent
VSL = shutil.which("vsl", path=str(Path(sys.executable).parent)) or shutil.which("vsl")
NOBODY = 65534


def fixtures(root: Path, demo: Path, learned: Path) -> Fixtures:
    """Valid input of every kind the verbs read, under ``root`` (readable by every user)."""
    root.mkdir(parents=True, exist_ok=True)
    os.chmod(root, 0o755)
    base = root / "fixtures"
    base.mkdir()
    shutil.copy(HERE.parent / "sim" / "tasks" / "alphabet-ordering.toml", base / "alphabet-ordering.toml")
    shutil.copytree(demo, base / "demo")
    shutil.copytree(learned, base / "learned")
    (base / "domain.pddl").write_text("(define (domain d) (:requirements :strips) (:predicates (p) (q))\n"
                                      " (:action a :parameters () :precondition (p) :effect (and (q) (not (p)))))\n")
    (base / "problem.pddl").write_text("(define (problem x) (:domain d) (:init (p)) (:goal (q)))\n")
    (base / "checkout").mkdir()
    (base / "domains").mkdir()
    _study(base / "study")
    for p in [base, *base.rglob("*")]:
        os.chmod(p, 0o755 if p.is_dir() else 0o644)
    values = {"task": base / "alphabet-ordering.toml", "demonstration": base / "demo",
              "demonstration or learned task": base / "learned", "study": base / "study",
              "PDDL": base / "problem.pddl", "domain": base / "domain.pddl", "problem": base / "problem.pddl",
              "image": base / "demo" / "op01_pre.png", "depth": base / "demo" / "op01_pre_depth.png",
              "checkout": base / "checkout", "PDDL domains": base / "domains"}
    cases = root / "cases"
    cases.mkdir()
    os.chmod(cases, 0o755)
    return Fixtures(cases, values)


def _study(out: Path) -> None:
    """A study folder as vsl compare --out writes one, of two episodes that ran no simulator."""
    from sim.experiments.study import compare

    class Recorded:
        name, workers = "recorded", 1

        def describe(self):
            return "recorded"

        def run(self, fn, items, on_done):
            for k, job in enumerate(items):
                on_done(k, {"key": job.key, "task": job.task, "mode": job.mode, "seed": job.seed,
                            "variant": job.variant, "planner": job.planner, "success": job.seed % 2 == 0,
                            "operations": [], "timings": {"wall_s": 1.0}, "reproduction": {}})

    compare("roof-placement", 1, backend=Recorded(), out=out)


def digest(paths) -> dict[str, str]:
    out = {}
    for root in paths:
        root = Path(root)
        if root.is_symlink() or not root.exists():
            continue
        files = [root] if root.is_file() else [p for p in root.rglob("*") if p.is_file() and not p.is_symlink()]
        for p in files:
            try:
                out[os.fsdecode(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
            except OSError:
                out[os.fsdecode(p)] = "unreadable"
    return out


def hidden(folder: Path | None) -> set[str]:
    """The hidden names under a case's folder (what a write's temporary file or folder is called)."""
    if folder is None or not folder.is_dir():
        return set()
    return {os.fsdecode(p) for p in folder.rglob(".*")}


class Worker:
    """A :mod:`sweep_child` process that runs cases one after another; a new one after a crash."""

    def __init__(self, kind: str, mount: Path | None = None):
        self.kind, self.mount, self.proc, self.crashes = kind, mount, None, 0

    def _start(self) -> None:
        r, w = os.pipe()
        env = dict(os.environ)
        prefix: list[str] = []
        if self.kind == "user" and os.geteuid() == 0:
            env["SWEEP_USER"] = str(NOBODY)
        if self.kind == "disk":
            env.update(SWEEP_MOUNT=str(self.mount), SWEEP_SIZE="2m", TMPDIR=str(self.mount))
            prefix = ["unshare", "-m", "--propagation", "private"]
        self.proc = subprocess.Popen([*prefix, sys.executable, str(HERE / "sweep_child.py"), str(w)],
                                     stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     pass_fds=(w,), env=env, cwd="/", start_new_session=True)
        os.close(w)
        self.out = os.fdopen(r, "r")
        assert json.loads(self._line(120) or "{}").get("ready"), f"the {self.kind} worker did not start"

    def _line(self, timeout: float) -> str | None:
        ready, _, _ = select.select([self.out], [], [], timeout)
        return self.out.readline() if ready else None

    def run(self, case: Case, argv: list[str]) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        job = {"argv": argv, "timeout": case.timeout, "fsize": case.fsize, "fill": case.fill, "stage": case.stage}
        self.proc.stdin.write((json.dumps(job) + "\n").encode())
        self.proc.stdin.flush()
        line = self._line(case.timeout + 60)
        if line:
            return json.loads(line)
        died = self.proc.poll()
        self.stop()
        if died is not None:  # the worker was killed while it ran the case: a crash
            self.crashes += 1
            return {"status": "crash", "stderr": f"the process died: {died}", "stdout": "", "seconds": 0, "files": []}
        return {"status": "timeout", "stderr": "", "stdout": "", "seconds": case.timeout, "files": []}

    def stop(self) -> None:
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except OSError:
                pass
            self.proc.wait()
            self.proc = None


def session_left(pid: int) -> list[str]:
    out = subprocess.run(["ps", "-e", "-o", "pid=,ppid=,sid=,stat=,args="], capture_output=True, text=True).stdout
    rows = [line.split(None, 4) for line in out.splitlines() if line.strip()]
    return [r[4] for r in rows if pid in (int(r[1]), int(r[2])) and int(r[0]) != pid and not r[3].startswith("Z")]


def run_signal(case: Case) -> dict:
    """The case's command as a real process in a session of its own, ``case.signal`` after 1.5 s."""
    proc = subprocess.Popen([VSL, *case.argv[0:]], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    time.sleep(1.5)
    t0 = time.monotonic()
    sent = proc.poll() is None
    if sent:
        os.kill(proc.pid, getattr(signal, case.signal))
    try:
        out, err = proc.communicate(timeout=case.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return {"status": "timeout", "stderr": err.decode("utf-8", "replace"), "stdout": "", "seconds": case.timeout}
    stopped = time.monotonic() - t0
    time.sleep(0.5)
    left = session_left(proc.pid)
    return {"status": proc.returncode, "stderr": err.decode("utf-8", "replace"), "stdout": out.decode("utf-8", "replace"),
            "seconds": stopped, "left": left, "sent": sent}


EXITS = {"refuse": (1,), "usage": (2,), "accept": (0,), "done": (0, 3), "either": (0, 1, 2, 3)}


def judge(case: Case, r: dict, before: dict, after: dict, new_hidden: set[str]) -> str:
    """The case's outcome (see :mod:`sweep`)."""
    status, err = r["status"], r["stderr"]
    if status in ("crash", "timeout", "traceback") or "Traceback" in err:
        return status if status in ("crash", "timeout") else "traceback"
    if isinstance(status, int) and status < 0:
        return "crash"
    changed = [k for k, v in before.items() if after.get(k) != v]
    if changed:
        return "changed"
    if new_hidden or [f for f in r.get("files", []) if os.path.basename(f).startswith(".")]:
        return "half-written"
    lines = [line for line in err.strip().splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("vsl: error: ")]
    if case.expect == "stop":
        if r.get("left"):
            return "processes left"
        if r.get("sent") and status not in (0, 1, 3, 130, 143) or r["seconds"] > 10:
            return "wrong exit"
        return "ok"
    if status not in EXITS[case.expect]:
        return "silent accept" if status in (0, 3) else "wrong exit"
    if status in (1, 2) and (len(errors) != 1 or lines[-1] != errors[0]):
        return "not one line"
    return "ok"


def run(cases: list[Case], fx: Fixtures, log=None) -> list[tuple[Case, str, dict]]:
    """Every case run and judged, in order; ``log`` gets a line for each that is not ``ok``."""
    from faults import can_mount

    workers: dict[str, Worker] = {}
    mount = fx.root.parent / "disk"
    mount.mkdir(exist_ok=True)
    results = []
    try:
        for case in cases:
            if case.worker == "disk" and not can_mount():
                results.append((case, "skipped", {}))
                continue
            argv = [a.replace("@DISK@", str(mount)) for a in case.argv]
            home = next((fx.root / a[len(str(fx.root)) + 1:].split("/")[0] for a in argv
                         if a.startswith(str(fx.root) + "/")), None)
            before, hidden_before = digest(case.keep), hidden(home)
            if case.signal:
                r = run_signal(Case(**{**case.__dict__, "argv": argv}))
            else:
                worker = workers.setdefault(case.worker, Worker(case.worker, mount))
                r = worker.run(case, argv)
            outcome = judge(case, r, before, digest(case.keep), hidden(home) - hidden_before)
            results.append((case, outcome, r))
            if outcome != "ok" and log is not None:
                last = (r.get("stderr") or "").strip().splitlines()[-1:] or [""]
                print(f"  {case.cls} {case.verb} {case.label[:60]}: {outcome} (exit {r.get('status')}): "
                      f"{last[0][:220]}", file=log, flush=True)
    finally:
        for w in workers.values():
            w.stop()
    return results


def table(results) -> str:
    """Cases per class and verb, and how many of each outcome."""
    per = defaultdict(Counter)
    for case, outcome, _ in results:
        per[(case.cls, case.verb)][outcome] += 1
    kinds = sorted({o for c in per.values() for o in c} - {"ok"})
    head = f"{'class':<12} {'verb':<8} {'cases':>6} {'ok':>6}" + "".join(f" {k:>14}" for k in kinds)
    rows = [head]
    for (cls, verb), c in per.items():
        rows.append(f"{cls:<12} {verb:<8} {sum(c.values()):>6} {c['ok']:>6}" + "".join(f" {c[k]:>14}" for k in kinds))
    total = Counter()
    for c in per.values():
        total.update(c)
    rows.append(f"{'all':<12} {'':<8} {sum(total.values()):>6} {total['ok']:>6}" +
                "".join(f" {total[k]:>14}" for k in kinds))
    return "\n".join(rows)
