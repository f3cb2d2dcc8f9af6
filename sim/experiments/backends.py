"""Where a study's jobs run: a pool of local processes (the default), or Ray tasks on a
local Ray started for the run or on an existing cluster (``pip install -e '.[ray]'``).

A backend runs ``fn`` on every item and calls ``on_done(index, result)`` in the calling
process as each finishes, in the order they finish. A job whose process dies gives an
:class:`JobLost` as its result instead. On Ctrl-C (``KeyboardInterrupt``) the backend
cancels what is queued, ends what runs (processes and the planners they started) and
raises :class:`StudyInterrupted`; what finished has already been handed to ``on_done``.

Each worker is held to one thread for OpenCV and BLAS (the episodes are the parallelism),
and the default worker count is the number of cores this process may use.
"""

from __future__ import annotations

import importlib.util
import multiprocessing
import os
import signal
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from vsl.errors import VslError

BACKENDS = ("pool", "ray")

#: Environment of a worker: one thread for the numerical libraries.
ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                     "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")}


class StudyInterrupted(VslError):
    """The study was stopped (Ctrl-C or SIGTERM); the episodes that finished were kept.

    Its message says what was kept, not how the study was stopped: the command line, which saw the
    signal, says that."""


class JobLost(Exception):
    """A job's worker died or was lost before it returned (the job counts as broken)."""


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return max(1, os.cpu_count() or 1)


def hold_to_one_thread() -> None:
    """In a worker: one thread for OpenCV and BLAS, and its own process group, so that Ctrl-C
    in the terminal reaches the study (which ends the workers) and not each worker."""
    os.environ.update(ONE_THREAD)
    try:
        os.setpgrp()
    except OSError:
        pass
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from sim.process import tune_for_episodes

    tune_for_episodes()


def _die_with_parent() -> None:
    """On Linux, ask the kernel to end this worker when the study's process ends, however it
    ends (a worker in its own process group would otherwise outlive a killed study)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


@contextmanager
def _children_environment(env: dict[str, str]) -> Iterator[None]:
    """``env`` in the environment that the pool's processes start with (restored after)."""
    before = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in before.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _kill_group(pid: int) -> None:
    """End a worker and everything it started (a planner's child, Fast Downward)."""
    for kill in (lambda: os.killpg(pid, signal.SIGKILL), lambda: os.kill(pid, signal.SIGKILL)):
        try:
            kill()
            return
        except (ProcessLookupError, PermissionError, OSError):
            continue


class PoolBackend:
    """Local worker processes (``spawn``: each starts fresh, as a Ray worker does)."""

    name = "pool"

    def __init__(self, workers: int = 0):
        self.workers = workers or usable_cores()

    def describe(self) -> str:
        return f"{self.workers} worker process{'' if self.workers == 1 else 'es'}"

    def run(self, fn: Callable[[Any], Any], items: Sequence[Any], on_done: Callable[[int, Any], None]) -> None:
        if not items:
            return
        workers = max(1, min(self.workers, len(items)))
        with _children_environment(ONE_THREAD):
            pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                       initializer=hold_to_one_thread)
            try:
                futures = {pool.submit(fn, item): k for k, item in enumerate(items)}
                pending = set(futures)
                while pending:
                    done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                    for future in done:
                        try:
                            result = future.result()
                        except Exception as e:  # the worker process died (BrokenProcessPool)
                            result = JobLost(f"{type(e).__name__}: {e}")
                        on_done(futures[future], result)
            except KeyboardInterrupt:
                self._stop(pool)
                raise StudyInterrupted("the study was stopped") from None
            except BaseException:  # what was finished could not be kept (a full disk): stop the rest
                self._stop(pool)
                raise
            pool.shutdown(wait=True)

    @staticmethod
    def _stop(pool: ProcessPoolExecutor) -> None:
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            if p.pid is not None:
                _kill_group(p.pid)
        deadline = time.monotonic() + 3.0
        for p in processes:
            p.join(max(0.0, deadline - time.monotonic()))


class RayBackend:
    """Ray tasks, one CPU each: on a local Ray started for the run (``address=None``) or on an
    existing cluster (``address``, e.g. ``auto`` or ``ray://head:10001``). The cluster's nodes
    need vsl installed; the jobs carry the task files' text, so no shared file system."""

    name = "ray"

    def __init__(self, workers: int = 0, address: str | None = None):
        if importlib.util.find_spec("ray") is None:
            raise VslError("--backend ray needs Ray: pip install -e '.[ray]'")
        self.address, self.requested = address, workers
        self.workers = workers or usable_cores()

    def describe(self) -> str:
        where = f"the Ray cluster at {self.address}" if self.address else "a local Ray"
        return f"{self.workers} Ray workers on {where}"

    def _start(self):
        import ray

        started = not ray.is_initialized()
        if started:
            options: dict[str, Any] = {"runtime_env": {"env_vars": dict(ONE_THREAD)}, "log_to_driver": False,
                                       "include_dashboard": False, "configure_logging": False}
            if self.address:
                ray.init(address=self.address, **options)
            else:
                ray.init(num_cpus=self.workers, **options)
        if self.address and not self.requested:
            self.workers = int(ray.cluster_resources().get("CPU", self.workers))
        return ray, started

    def run(self, fn: Callable[[Any], Any], items: Sequence[Any], on_done: Callable[[int, Any], None]) -> None:
        if not items:
            return
        ray, started = self._start()
        try:
            remote = ray.remote(num_cpus=1, max_retries=0)(_in_ray_worker).options(name=getattr(fn, "__name__", "job"))
            refs = {remote.remote(fn, item): k for k, item in enumerate(items)}
            pending = list(refs)
            try:
                while pending:
                    done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                    for ref in done:
                        try:
                            result = ray.get(ref)
                        except Exception as e:  # the worker died or the node was lost
                            result = JobLost(f"{type(e).__name__}: {e}")
                        on_done(refs[ref], result)
            except BaseException as e:
                for ref in pending:
                    ray.cancel(ref, force=True, recursive=True)
                if isinstance(e, KeyboardInterrupt):
                    raise StudyInterrupted("the study was stopped") from None
                raise
        finally:
            if started:
                ray.shutdown()


def _in_ray_worker(fn: Callable[[Any], Any], item: Any) -> Any:
    from sim.process import tune_for_episodes

    tune_for_episodes()
    return fn(item)


def make_backend(name: str, workers: int = 0, address: str | None = None):
    """The backend called ``name`` (:data:`BACKENDS`)."""
    if name == "pool":
        if address:
            raise VslError("--address is for --backend ray")
        return PoolBackend(workers)
    if name == "ray":
        return RayBackend(workers, address)
    raise VslError(f"unknown backend {name!r} (known: {', '.join(BACKENDS)})")


__all__ = ["BACKENDS", "JobLost", "PoolBackend", "RayBackend", "StudyInterrupted", "make_backend", "usable_cores",
           "hold_to_one_thread"]
