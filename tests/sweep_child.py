"""The sweep's worker: runs ``vsl`` command lines one after another in this process, through the
installed package's ``vsl.cli.main.main`` (what the ``vsl`` console script calls), and reports
each on the file descriptor given as its first argument, one JSON line per case.

A case (one JSON line on stdin): ``argv``; ``timeout`` seconds; optionally ``fsize`` (a file-size
limit in bytes for the case, RLIMIT_FSIZE's soft limit, put back after) and ``fill`` (the small
disk of this worker, ``SWEEP_MOUNT``, emptied, given the case's ``stage`` files and filled to the
last byte first; what the case left there is reported). Its standard output and error are caught
at the descriptors, into pipes, so what C code writes is caught too. A case that ends in an exception
other than SystemExit is a ``traceback``; one that runs past its time a ``timeout``; one that kills
this process (a crash) is noticed by the parent, which starts a new worker for the rest.
"""

import json
import os
import resource
import shutil
import signal
import sys
import threading
import time
import traceback


class Timeout(BaseException):
    pass


def _alarm(signum, frame):
    raise Timeout()


def _fill(folder: str) -> None:
    with open(os.path.join(folder, ".fill"), "wb") as f:
        try:
            while True:
                f.write(b"\0" * 65536)
                f.flush()
        except OSError:
            pass
        try:
            while True:
                f.write(b"\0" * 512)
                f.flush()
        except OSError:
            pass


def _listing(folder: str) -> list[str]:
    found = []
    for where, dirs, names in os.walk(folder):
        found += [os.path.relpath(os.path.join(where, n), folder) for n in [*names, *dirs] if n != ".fill"]
    return sorted(found)


class Capture:
    """A descriptor (1 or 2) redirected into a pipe that a thread drains (no file is written: a
    case may run with a file-size limit of 0 or on a full disk)."""

    def __init__(self, fd: int):
        self.fd, self.saved, self.chunks = fd, os.dup(fd), []
        r, w = os.pipe()
        os.dup2(w, fd)
        os.close(w)
        self.thread = threading.Thread(target=self._drain, args=(r,), daemon=True)
        self.thread.start()

    def _drain(self, r: int) -> None:
        while True:
            chunk = os.read(r, 65536)
            if not chunk:
                break
            self.chunks.append(chunk)
        os.close(r)

    def close(self) -> str:
        os.dup2(self.saved, self.fd)  # the pipe's last writer closed: the thread ends
        os.close(self.saved)
        self.thread.join(10)
        return b"".join(self.chunks)[-8000:].decode("utf-8", "replace")


def _stage(case: dict) -> None:
    """Copy what the case reads onto the small disk, then fill it to the last byte."""
    mount = os.environ["SWEEP_MOUNT"]
    for name in os.listdir(mount):
        path = os.path.join(mount, name)
        shutil.rmtree(path) if os.path.isdir(path) and not os.path.islink(path) else os.unlink(path)
    for name, src in case.get("stage", {}).items():
        (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, os.path.join(mount, name))
    _fill(mount)


def run_case(case: dict) -> dict:
    from vsl.cli.main import main

    limits = resource.getrlimit(resource.RLIMIT_FSIZE)
    before = []
    if case.get("fill"):
        _stage(case)
        before = _listing(os.environ["SWEEP_MOUNT"])
    sys.stdout.flush()
    sys.stderr.flush()
    out, err = Capture(1), Capture(2)
    status, t0 = None, time.monotonic()
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, case.get("timeout", 120))
    try:
        if case.get("fsize") is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (case["fsize"], limits[1]))
        try:
            status = main(case["argv"])
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        except Timeout:
            status = "timeout"
        except BaseException:
            traceback.print_exc()
            status = "traceback"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        resource.setrlimit(resource.RLIMIT_FSIZE, limits)
        sys.stdout.flush()
        sys.stderr.flush()
        stdout, stderr = out.close(), err.close()
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    seconds = time.monotonic() - t0
    files = sorted(set(_listing(os.environ["SWEEP_MOUNT"])) - set(before)) if case.get("fill") else []
    return {"status": status, "stdout": stdout[-4000:], "stderr": stderr, "seconds": seconds, "files": files}


def main() -> None:
    report = os.fdopen(int(sys.argv[1]), "w")
    mount = os.environ.get("SWEEP_MOUNT")
    if mount:  # a small disk of its own: a tmpfs mounted in this mount namespace
        import subprocess

        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={os.environ['SWEEP_SIZE']}", "tmpfs", mount],
                       check=True)
        os.chmod(mount, 0o777)
    user = os.environ.get("SWEEP_USER")
    if user:  # run as this user (the permissions' class, when the sweep runs as root)
        os.setgid(int(user))
        os.setuid(int(user))
    report.write(json.dumps({"ready": True}) + "\n")
    report.flush()
    for line in sys.stdin:
        result = run_case(json.loads(line))
        report.write(json.dumps(result) + "\n")
        report.flush()


if __name__ == "__main__":
    main()
