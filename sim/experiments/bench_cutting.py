"""What cutting a recording costs: frames a second, and peak memory on a long film.

:func:`write_film` draws a long recording cheaply, straight with OpenCV (no simulator): a
textured table, a few patterned blocks, and every ``every_s`` seconds a hand and sleeved arm
that reach in from the right edge, pause at a block, carry it elsewhere, pause and leave (now
and then without moving anything), with sensor noise and a flicker of the light, written as
an mp4 one frame at a time. :func:`run` cuts it in a fresh process (so that nothing the drawing
kept counts) and reports the frames a second of reading and cutting together and of cutting
alone, the process's peak resident memory beside an idle one's, what the film would take in
memory whole, and whether exactly the operations drawn were found.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np


def _look(rng: np.random.Generator, w: int, h: int, colour) -> np.ndarray:
    pattern = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 2.0)
    top = np.array(colour, np.float32) * (1 + 0.5 * np.clip(pattern / pattern.std(), -1.5, 1.5))[:, :, None]
    return np.clip(top, 10, 215).astype(np.uint8)


def write_film(path: Path, minutes: float = 10.0, size: tuple[int, int] = (1280, 960), fps: float = 10.0,
               every_s: float = 20.0, seed: int = 0) -> dict:
    """Draw a film of ``minutes`` into ``path`` (mp4); returns how many frames and operations it has."""
    rng = np.random.default_rng(seed)
    w, h = size
    s = w / 640  # drawn at any size like at 640 wide
    grain = cv2.resize(rng.normal(0, 10, (h // 8, w // 8)).astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)
    table = np.clip(np.array([196, 184, 160], np.float32) + grain[:, :, None], 0, 255).astype(np.uint8)
    bw, bh = int(50 * s), int(36 * s)
    colours = [(200, 40, 40), (40, 60, 190), (40, 150, 60), (200, 160, 30)]
    blocks = [[int((120 + 130 * k) * s), int(rng.uniform(120, 360) * s)] for k in range(len(colours))]
    looks = [_look(rng, bw, bh, c) for c in colours]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    noise = np.empty((h, w, 3), np.int16)
    n = int(round(minutes * 60 * fps))
    period = int(round(every_s * fps))
    moves, plan = 0, None

    def paste(img, k, x, y):
        x0, y0 = max(0, x - bw // 2), max(0, y - bh // 2)
        img[y0:y0 + bh, x0:x0 + bw] = looks[k][: img.shape[0] - y0, : img.shape[1] - x0]

    for i in range(n):
        t = i % period
        if t == 0 and i + period <= n:  # a new motion: one block somewhere else, or (one in four) none
            k = int(rng.integers(0, len(blocks)))
            to = [int(rng.uniform(60, 580) * s), int(rng.uniform(60, 420) * s)]
            plan = (k, list(blocks[k]), to if rng.random() > 0.25 else None)
            moves += plan[2] is not None
        img = table.copy()
        hand = None
        if plan is not None and 10 <= t < 70:  # 6 s of motion after 1 s of stillness
            k, start, to = plan
            phase = (t - 10) / 60
            end = to or start
            if phase < 0.25:
                a, b, f = (w + 60 * s, start[1]), start, phase / 0.25
            elif phase < 0.4:
                a, b, f = start, start, 0
            elif phase < 0.65:
                a, b, f = start, end, (phase - 0.4) / 0.25
            elif phase < 0.8:
                a, b, f = end, end, 0
            else:
                a, b, f = end, (w + 60 * s, end[1]), (phase - 0.8) / 0.2
            hand = (int(a[0] + f * (b[0] - a[0])), int(a[1] + f * (b[1] - a[1])))
            if to is not None and 0.4 <= phase < 0.65:
                blocks[k] = list(hand)
            elif to is not None and phase >= 0.65:
                blocks[k] = list(to)
        for k, (x, y) in enumerate(blocks):
            paste(img, k, x, y)
        if hand is not None:
            x, y = hand
            cv2.line(img, (w + int(60 * s), y + int(80 * s)), (x + int(35 * s), y + int(10 * s)), (70, 80, 120),
                     int(40 * s))
            cv2.ellipse(img, (x + int(14 * s), y), (int(30 * s), int(22 * s)), 0, 0, 360, (224, 172, 150), -1)
        cv2.randn(noise, 0, 3)
        gain = 1 + rng.uniform(-0.02, 0.02)
        frame = cv2.convertScaleAbs(cv2.add(img.astype(np.int16), noise, dtype=cv2.CV_16S), alpha=gain)
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        if t == 70 and plan is not None:
            plan = None
    writer.release()
    return {"frames": n, "operations": moves, "size": [w, h], "fps": fps, "minutes": minutes}


def _rss_mb() -> float:
    """The process's resident memory now (Linux), 0 where it cannot be read."""
    try:
        with open("/proc/self/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:")) / 1024.0
    except (OSError, StopIteration, ValueError):
        return 0.0


def _peak_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kilobytes on Linux


def cut_child(path: str) -> dict:
    """In a fresh process: cut the film at ``path``; the figures as a dict (printed as JSON by :func:`run`)."""
    from vsl.camera.cutting import Cutter
    from vsl.camera.recording import Frame, open_recording, read_frames

    idle = _rss_mb()
    rec = open_recording(path)
    cutter = Cutter(where=path)
    most = [idle]

    def watched(frames):  # the resident memory every 50 frames
        for f in frames:
            if f.index % 50 == 0:
                most.append(_rss_mb())
            yield f
    t0, c0 = time.perf_counter(), time.process_time()
    found = sum(1 for _ in cutter.run(watched(read_frames(rec))))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    frames, peak = cutter.last_frame.index + 1, _peak_rss_mb()
    # cutting alone, the frames already decoded: the film's first 40 frames, fed five times over
    sample = [f.rgb for f, _ in zip(read_frames(rec), range(40))]
    alone = Cutter(where=path)
    t1 = time.perf_counter()
    for k in range(5 * len(sample)):
        alone.feed(Frame(k, k / rec.fps, sample[k % len(sample)]))
    alone_s = time.perf_counter() - t1
    h, w = sample[0].shape[:2]
    return {"frames": frames, "operations_found": found, "seconds": wall, "cpu_seconds": cpu,
            "fps_read_and_cut": frames / wall, "fps_read_and_cut_per_cpu_second": frames / max(cpu, 1e-9), "fps_cut_alone": 5 * len(sample) / alone_s,
            "peak_rss_mb": peak, "idle_rss_mb": idle, "most_rss_while_cutting_mb": max(most), "film_in_memory_mb": frames * w * h * 3 / 2 ** 20}


def run(minutes: float = 10.0, size: tuple[int, int] = (1280, 960), film: Path | None = None,
        keep: bool = False) -> dict:
    """Write the film (to ``film``, else a temporary file) and cut it in a fresh process."""
    folder = None
    if film is None:
        folder = Path(tempfile.mkdtemp(prefix="vsl-bench-cutting-"))
        film = folder / "film.mp4"
    t0 = time.perf_counter()
    drawn = write_film(film, minutes, size)
    drawing = time.perf_counter() - t0
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENCV_FOR_THREADS_NUM": "1"}
    code = ("import json, sys, cv2; cv2.setNumThreads(1); from sim.experiments.bench_cutting import cut_child; "
            "print(json.dumps(cut_child(sys.argv[1])))")
    out = subprocess.run([sys.executable, "-c", code, str(film)], capture_output=True, text=True, env=env, check=True)
    result = {**json.loads(out.stdout.strip().splitlines()[-1]), "drawn": drawn, "drawing_s": drawing,
              "film": str(film), "film_mb_on_disk": film.stat().st_size / 2 ** 20}
    result["exact"] = result["operations_found"] == drawn["operations"]
    if folder is not None and not keep:
        film.unlink(missing_ok=True)
        folder.rmdir()
    return result


__all__ = ["cut_child", "run", "write_film"]
