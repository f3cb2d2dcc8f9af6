"""Running the installed ``vsl`` as a user does, and what a refusal must look like: one
``vsl: error: ...`` line (the last on stderr; a progress bar before it is not an error), the
documented exit status, no traceback, and the user's files unchanged byte for byte.

Faults of the disk: :func:`file_size_limit` (``RLIMIT_FSIZE`` in the child: writes past it end
in EFBIG) and :func:`on_small_disk` (a tmpfs of a few hundred kilobytes mounted in a mount
namespace of the child's own, so that a write ends in ENOSPC; root only, else skipped).
"""

from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

VSL = shutil.which("vsl", path=str(Path(sys.executable).parent)) or shutil.which("vsl")
ROOT = Path(__file__).resolve().parents[1]
TASKS = ROOT / "sim" / "tasks"


def vsl(*args, cwd=None, timeout=600, env=None, preexec_fn=None) -> subprocess.CompletedProcess:
    """The installed ``vsl`` with ``args`` (paths as bytes or text), its output captured."""
    argv = [VSL, *(a if isinstance(a, bytes) else str(a) for a in args)]
    return subprocess.run(argv, capture_output=True, cwd=cwd, timeout=timeout, stdin=subprocess.DEVNULL,
                          env=env, preexec_fn=preexec_fn, text=False)


def text(r: subprocess.CompletedProcess) -> tuple[str, str]:
    return (r.stdout.decode("utf-8", "replace"), r.stderr.decode("utf-8", "replace"))


def refusal(r: subprocess.CompletedProcess, status: int = 1) -> str | None:
    """Why ``r`` is not a proper refusal with ``status`` (None if it is one)."""
    err = text(r)[1]
    lines = [line for line in err.strip().splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("vsl: error: ")]
    if "Traceback" in err:
        return f"a traceback: {err[-800:]}"
    if r.returncode != status:
        return f"exit {r.returncode}, not {status}: {err[-800:]}"
    if len(errors) != 1 or lines[-1] != errors[0]:
        return f"not one 'vsl: error:' line last: {err[-800:]}"
    return None


def refused(r: subprocess.CompletedProcess, status: int = 1, says: str = "") -> str:
    """Assert ``r`` is one ``vsl: error:`` line with ``status`` that says ``says``; the line."""
    why = refusal(r, status)
    assert why is None, why
    line = text(r)[1].strip().splitlines()[-1]
    assert says in line, line
    return line


def accepted(r: subprocess.CompletedProcess) -> str:
    out, err = text(r)
    assert r.returncode == 0, (r.returncode, err[-2000:])
    assert "Traceback" not in err and "vsl: error" not in err, err[-2000:]
    return out


def snapshot(*roots: Path) -> dict[str, str]:
    """Every file under ``roots`` (and each root that is a file): path -> SHA-256 of its bytes."""
    out = {}
    for root in roots:
        root = Path(root)
        paths = [root] if root.is_file() else sorted(p for p in root.rglob("*") if p.is_file()) if root.exists() else []
        for p in paths:
            out[os.fsdecode(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def leftovers(*folders: Path) -> list[str]:
    """Temporary files or folders a write left (hidden names that the atomic writes use)."""
    found = []
    for folder in folders:
        if Path(folder).is_dir():
            found += [os.fsdecode(p) for p in Path(folder).rglob(".*") if ".tmp" in p.name or p.name.count(".") >= 2]
    return found


def file_size_limit(limit: int):
    """A ``preexec_fn``: writes in the child beyond ``limit`` bytes fail with EFBIG."""
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return cap


SMALL_DISK = r"""
import json, os, shutil, subprocess, sys, hashlib
mount, size, seed, argv = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), json.loads(sys.argv[4])
subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", mount], check=True)
for name, src in seed.items():
    (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, os.path.join(mount, name))
r = subprocess.run(argv, capture_output=True, stdin=subprocess.DEVNULL)
files = {}
for folder, _, names in os.walk(mount):
    for n in names:
        p = os.path.join(folder, n)
        files[os.path.relpath(p, mount)] = hashlib.sha256(open(p, "rb").read()).hexdigest()
print(json.dumps({"rc": r.returncode, "stderr": r.stderr.decode("utf-8", "replace"), "files": files}))
"""


def can_mount() -> bool:
    if os.geteuid() != 0 or not shutil.which("unshare"):
        return False
    r = subprocess.run(["unshare", "-m", "--propagation", "private", "true"], capture_output=True)
    return r.returncode == 0


def on_small_disk(mount: Path, args: list, seed: dict[str, Path] | None = None, size: str = "1m") -> dict:
    """Run ``vsl args`` with a tmpfs of ``size`` at ``mount`` (seeded with ``seed``: name in the
    tmpfs -> file or folder to copy there first), which fills up as it writes. Returns the
    exit status, stderr, and every file on the tmpfs afterwards (name -> SHA-256). The tmpfs
    exists in the child's own mount namespace only, and is gone when it ends."""
    if not can_mount():
        pytest.skip("a small disk needs root and unshare (a mount namespace of its own)")
    Path(mount).mkdir(parents=True, exist_ok=True)
    argv = [VSL, *map(os.fsdecode, args)]
    r = subprocess.run(["unshare", "-m", "--propagation", "private", sys.executable, "-c", SMALL_DISK,
                        os.fsdecode(mount), size, json.dumps({k: os.fsdecode(v) for k, v in (seed or {}).items()}),
                        json.dumps(argv)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def task_file(folder: Path, name: str, text_: str) -> Path:
    path = Path(folder) / name
    path.write_text(text_, encoding="utf-8")
    return path


def base_task(name: str = "alphabet-ordering") -> str:
    return (TASKS / f"{name}.toml").read_text(encoding="utf-8")
