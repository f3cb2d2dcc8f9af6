"""The ``video`` variant's demonstration: the tutor filmed, the film cut into operations by stillness.

The simulated tutor performs the task with its hand and arm in view (:func:`sim.tutor.film_demonstration`),
its frames go one at a time to the same cutter that ``vsl learn`` runs on a recording
(:class:`vsl.camera.cutting.Cutter`), and the frames it chose become the demonstration; the film
itself is never kept. The robot calibrates from the fiducials in the first frame it chose, as it
does from the first still. A process keeps the last film's demonstration, so that the two modes
of one seed (run one after the other) watch one film, as they watch one set of stills.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sim.tutor import FilmParams, film_demonstration
from sim.world import SimWorld
from vsl.camera.cutting import Cutter, CutParams
from vsl.camera.fiducials import calibrate
from vsl.errors import VslError
from vsl.learning.demonstration import Demonstration, Operation
from vsl.records import Snapshot

_last: tuple[tuple, tuple[Demonstration, dict]] | None = None


def filmed_demonstration(task, camera, seed: int, params: FilmParams | None = None, cut: CutParams | None = None,
                         progress=None) -> tuple[Demonstration, dict[str, tuple[float, float]]]:
    """The demonstration the robot cuts from the tutor's film of ``task`` for ``seed`` (its
    ``source["cut"]`` says how many operations were found of how many shown, and in what frames),
    and where each landmark lay in it (ground truth, for the bench alone)."""
    global _last
    params = params or FilmParams()
    key = (task.name, repr(task), camera, seed, params, cut)
    if _last is not None and _last[0] == key:
        return _last[1]
    k = camera.intrinsics()
    with SimWorld.create(task, camera, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([seed, 1]))
        landmarks = {n: (world.scene.pose(n).x, world.scene.pose(n).y)
                     for n, b in world.scene.bodies.items() if b.kind == "landmark"}
        cutter = Cutter(cut or CutParams(), f"{task.name} film (seed {seed})")
        frames = film_demonstration(world.scene, task, np.random.default_rng([seed, 6]), params)
        cuts = list(cutter.run(frames, progress, 0))
        ops = [Operation(Snapshot(c.pre.rgb, c.pre.depth, k), Snapshot(c.post.rgb, c.post.depth, k)) for c in cuts]
        if not ops:
            raise VslError(f"{cutter.where}: no operation found in {cutter.last_frame.index + 1} frames")
        calibration = calibrate(ops[0].pre.rgb, world.scene.fiducials, k)
        fiducials = world.scene.fiducials.to_dict()
    found = [{"pre_frame": c.pre.index, "post_frame": c.post.index} for c in cuts]
    source = {"task": task.name, "seed": seed, "fiducials": fiducials,
              "camera": {"tilt_deg": camera.tilt_deg, "distance": camera.distance, "width": camera.width,
                         "height": camera.height},
              "cut": {"frames": cutter.last_frame.index + 1, "fps": params.fps, "shown": len(task.demo_operations),
                      "found": len(ops), "operations": found, "warnings": list(cutter.warnings)}}
    demo = Demonstration(calibration, tuple(ops), source)
    _last = (key, (demo, landmarks))
    return demo, landmarks


def write_film(task, camera, seed: int, folder, video: str = "tutor.mp4", params: FilmParams | None = None,
               progress=None) -> dict:
    """Film the tutor's demonstration of ``task`` for ``seed`` into the demonstration folder
    ``folder``: the recording ``video`` (a video file, colour only, or ``frames/``: numbered PNGs
    with their depth beside them) and a ``demo.json`` that names it, with the calibration from the
    fiducials in its first frame. The folder is written whole and put in place at the end.
    Returns what was written (frames, seconds, the calibration's residuals)."""
    import cv2
    from pathlib import Path

    from vsl.camera.recording import DEPTH_SUFFIX
    from vsl.io import atomic_write_json, depth_to_mm_png, folder_in_place
    from vsl.learning.demonstration import FORMAT, MANIFEST

    params = params or FilmParams()
    folder, k = Path(folder), camera.intrinsics()
    frames_folder = video.endswith("/")
    with folder_in_place(folder, MANIFEST, VslError) as tmp, SimWorld.create(task, camera, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([seed, 1]))
        writer = None if frames_folder else cv2.VideoWriter(str(tmp / video), cv2.VideoWriter_fourcc(*"mp4v"),
                                                            params.fps, (camera.width, camera.height))
        if frames_folder:
            (tmp / video).mkdir(parents=True)
        calibration, n = None, 0
        try:
            for frame in film_demonstration(world.scene, task, np.random.default_rng([seed, 6]), params):
                if calibration is None:  # the first frame: the table before the tutor's hand comes
                    calibration = calibrate(frame.rgb, world.scene.fiducials, k)
                if frames_folder:
                    name = tmp / video / f"{frame.index:06d}.png"
                    cv2.imwrite(str(name), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 1])
                    if frame.depth is not None:
                        cv2.imwrite(str(name.with_name(name.stem + DEPTH_SUFFIX)), depth_to_mm_png(frame.depth))
                else:
                    writer.write(cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
                n = frame.index + 1
                if progress is not None and n % 10 == 0:
                    progress(n, 0)
        finally:
            if writer is not None:
                writer.release()
        data = {"format": FORMAT, "calibration": calibration.to_dict(), "depth_unit": "mm", "video": video,
                "fps": params.fps,
                "source": {"task": task.name, "seed": seed, "fiducials": world.scene.fiducials.to_dict(),
                           "camera": {"tilt_deg": camera.tilt_deg, "distance": camera.distance,
                                      "width": camera.width, "height": camera.height},
                           "film": {"frames": n, "noise_sigma": params.noise_sigma, "flicker": params.flicker}}}
        atomic_write_json(tmp / MANIFEST, data)
    return {"frames": n, "seconds": n / params.fps, "residuals_mm": calibration.residuals_mm()}


__all__ = ["filmed_demonstration", "write_film"]
