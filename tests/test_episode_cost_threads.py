"""What makes an episode cheaper must not change it: OpenCV runs on one thread in a process tuned
for episodes, a view's SIFT features are the same on one thread as on several, and importing the
simulator alone changes nothing process-wide."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np

PROBE = ("import cv2; from numpy._core import multiarray as m; "
         "before = (cv2.getNumThreads(), m._get_madvise_hugepage()); {step}; "
         "print(before, (cv2.getNumThreads(), m._get_madvise_hugepage()))")


def _probe(step: str) -> tuple[str, str]:
    env = {k: v for k, v in __import__("os").environ.items() if not k.startswith(("OPENCV_", "NUMPY_", "VSL_"))}
    out = subprocess.run([sys.executable, "-c", PROBE.format(step=step)], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    before, after = out.stdout.strip().split(") (")
    return before + ")", "(" + after


def test_importing_the_simulator_changes_nothing_process_wide():
    before, after = _probe("import sim, sim.world, sim.experiments.episode")
    assert before == after


def test_a_process_tuned_for_episodes_runs_opencv_on_one_thread_with_small_pages():
    before, after = _probe("import sim.process; sim.process.tune_for_episodes()")
    assert after == "(1, False)"


def test_sift_is_the_same_on_one_thread_as_on_two():
    rng = np.random.default_rng(0)
    gray = cv2.GaussianBlur((rng.random((480, 640)) * 255).astype(np.uint8), (0, 0), 2.0)
    sift = cv2.SIFT_create(contrastThreshold=0.03, edgeThreshold=10.0)
    out = []
    try:
        for threads in (2, 1):
            cv2.setNumThreads(threads)
            kps, desc = sift.detectAndCompute(gray, None)
            out.append((np.array([(*k.pt, k.size, k.angle, k.response) for k in kps]), desc))
    finally:
        cv2.setNumThreads(1)
    assert len(out[0][0]) > 50
    assert np.array_equal(out[0][0], out[1][0])
    assert np.array_equal(out[0][1], out[1][1])
