"""Cutting a recording into operations by stillness.

The frames of a recording (:mod:`vsl.camera.recording`) come one at a time and are never all
held. The :class:`Cutter` takes them in order and finds the operations:

- Every frame is compared with the one before at a small size (:func:`glance`: about 320
  pixels wide, blurred), after the smooth gain that brings it to the other's brightness
  (:func:`vsl.camera.exposure.exposure_gain`), so that a flicker of the light or the camera's
  auto-exposure is not motion. A pixel differs where its largest channel difference is above
  the camera's noise (:data:`CutParams.noise_factor` times a low quantile of the differences,
  which noise sets and motion does not) and above a floor; the difference is opened to drop
  specks, and two frames are *alike* when no part of it is as large as ``min_area``.
- A *still spell* is a run of alike frames lasting ``still_s`` (and ``still_frames``).
- Each spell is compared with the last *still scene*. Where they differ in a part that touches
  the image's border, it is the tutor (a hand and arm reach in from outside the view), paused at
  a grasp or a release: not a scene. Where they do not differ, the hand came and went and
  nothing changed on the table: no operation. Otherwise the world changed: one operation, its
  pre image the last still frame of the last still scene, its post image the first frame of
  the new spell (the first still frame after the hand left); the spell is the still scene now.
- The parts of that change closer than ``merge`` are one region; a third region as large as
  ``second_object`` of the second is a second object moved in the same motion, a
  :class:`RecordingError` naming the frame times.

The first still spell of the recording is its first scene; a motion the recording ends in
(no still spell after it) is no operation and is reported as a warning. Nothing here knows
what is on the table: it sees only the frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator

import cv2
import numpy as np

from vsl.camera.exposure import exposure_gain, gain_image
from vsl.camera.recording import Frame, RecordingError

Progress = Callable[[int, int], None]


# ------------------------------------------------------------------------ comparing frames

@dataclass(frozen=True)
class CutParams:
    width: int = 320  # frames are compared this wide (pixels)
    blur_sigma: float = 1.0  # at that width
    noise_factor: float = 6.0  # a difference counts above this many times the noise's lower quartile ...
    min_threshold: float = 8.0  # ... and above this many grey levels
    min_area: float = 2e-4  # a part of the image smaller than this share of it is no motion and no change
    still_s: float = 0.3  # a still spell lasts at least this long ...
    still_frames: int = 3  # ... and this many frames
    border_px: int = 1  # a part this near the image's edge (at the compared width) touches it
    merge: float = 0.03  # parts closer than this share of the image's width are one region
    second_object: float = 0.25  # a third region this large relative to the second is another object moved


def glance(rgb: np.ndarray, params: CutParams | None = None) -> np.ndarray:
    """A frame made small and smooth for comparing: float32 (h, w, 3), ``params.width`` wide."""
    params = params or CutParams()
    h, w = rgb.shape[:2]
    if w > params.width:
        small = cv2.resize(rgb, (params.width, max(1, round(h * params.width / w))), interpolation=cv2.INTER_AREA)
    else:
        small = rgb
    return cv2.GaussianBlur(small.astype(np.float32), (0, 0), params.blur_sigma)


@dataclass(frozen=True, eq=False)
class Difference:
    """Where two glances differ: the mask and its parts' areas (pixels), boxes and whether they
    touch the image's border."""

    labels: np.ndarray  # (h, w) int32: the connected parts of the thresholded difference
    kept: list[int]  # the labels of the parts large enough to count
    areas: np.ndarray
    boxes: np.ndarray  # (n, 4) x, y, w, h
    touches_border: np.ndarray  # (n,) bool
    threshold: float

    @property
    def mask(self) -> np.ndarray:
        """(h, w) bool: the parts that count."""
        return np.isin(self.labels, self.kept)

    @property
    def changed(self) -> bool:
        return len(self.areas) > 0

    @property
    def tutor(self) -> bool:
        """Whether part of the difference reaches the image's edge (a hand and arm from outside)."""
        return bool(self.touches_border.any())


def compare(reference: np.ndarray, image: np.ndarray, params: CutParams | None = None) -> Difference:
    """Where glance ``image`` differs from glance ``reference`` beyond exposure and noise."""
    params = params or CutParams()
    if reference.shape != image.shape:
        raise RecordingError(f"frames of {reference.shape[1]}x{reference.shape[0]} and {image.shape[1]}x"
                             f"{image.shape[0]} (at the compared width): one camera films a recording")
    h, w = image.shape[:2]
    step = max(1, w // 64)
    coef = exposure_gain(reference, image, np.ones((h, w), bool), step=step)
    if coef is not None:
        image = image * gain_image(coef, (h, w))[:, :, None]
    d = cv2.absdiff(reference, image)
    d = np.maximum(np.maximum(d[:, :, 0], d[:, :, 1]), d[:, :, 2])
    # the noise: the lower quartile of the differences, which motion over up to three quarters
    # of the image leaves alone (of a sample, for speed)
    noise = float(np.partition(d[::step, ::step].ravel(), d[::step, ::step].size // 4)[d[::step, ::step].size // 4])
    threshold = max(params.min_threshold, params.noise_factor * noise)
    mask = cv2.morphologyEx((d > threshold).astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    keep = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= params.min_area * h * w]
    boxes = stats[keep, :4].reshape(-1, 4) if keep else np.zeros((0, 4), int)
    m = params.border_px
    touches = ((boxes[:, 0] <= m) | (boxes[:, 1] <= m) | (boxes[:, 0] + boxes[:, 2] >= w - m)
               | (boxes[:, 1] + boxes[:, 3] >= h - m))
    return Difference(labels, keep, stats[keep, cv2.CC_STAT_AREA].astype(float), boxes, touches, threshold)


def regions(difference: Difference, params: CutParams | None = None) -> np.ndarray:
    """The areas (pixels, largest first) of the difference's regions: its parts closer than
    ``params.merge`` of the image's width taken as one."""
    params = params or CutParams()
    mask = difference.mask
    k = max(3, int(round(params.merge * mask.shape[1])) | 1)
    joined = cv2.dilate(mask.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    n, labels = cv2.connectedComponents(joined, connectivity=8)
    areas = np.bincount(labels[mask], minlength=n)[1:]
    return np.sort(areas[areas > 0])[::-1].astype(float)


# ------------------------------------------------------------------------ cutting

@dataclass(frozen=True, eq=False)
class Cut:
    """One operation found in a recording: the last still frame before it and the first still
    frame after it, and how many regions changed."""

    pre: Frame
    post: Frame
    regions: int


@dataclass(frozen=True)
class Spell:
    """A stretch of a recording and what it was: ``scene`` (still, the table as it is), ``tutor``
    (still, the tutor's hand in view), ``nothing`` (a motion that changed nothing), ``operation``."""

    start: float
    end: float
    kind: str

    def to_dict(self) -> dict:
        return {"start": round(self.start, 3), "end": round(self.end, 3), "kind": self.kind}


def _times(a: Frame, b: Frame) -> str:
    return f"between {a.time:.1f} s and {b.time:.1f} s (frames {a.index}-{b.index})"


@dataclass
class Cutter:
    """Cuts a stream of frames into operations: :meth:`feed` every frame in order, then
    :meth:`finish`; see the module docstring. ``where`` names the recording in errors."""

    params: CutParams = field(default_factory=CutParams)
    where: str = "recording"
    spells: list[Spell] = field(default_factory=list)  # what happened, for a reader
    warnings: list[str] = field(default_factory=list)
    _last: tuple[Frame, np.ndarray] | None = None  # the frame before and its glance
    _run: list = field(default_factory=list)  # the current run of alike frames: [first frame, its glance, last frame]
    _run_kind: str = ""  # "" until the run is long enough to be a spell
    _scene: tuple[Frame, np.ndarray] | None = None  # the last still frame of the still scene, and its glance
    _moved_from: Frame | None = None  # the first frame of a motion since the still scene

    @property
    def last_frame(self) -> Frame | None:
        """The last frame fed (None before the first)."""
        return None if self._last is None else self._last[0]

    def feed(self, frame: Frame) -> Cut | None:
        """Take the next frame; the operation it ends, if it ends one."""
        g = glance(frame.rgb, self.params)
        last, self._last = self._last, (frame, g)
        if last is None or compare(last[1], g, self.params).changed:
            self._end_run(last[0] if last is not None else frame)
            self._run, self._run_kind = [frame, g, frame], ""
            return None
        self._run[2] = frame
        if self._run_kind in ("scene", "new"):
            self._scene = (frame, g)
            return None
        if self._run_kind or not self._long_enough():
            return None
        return self._classify(frame, g)

    def _long_enough(self) -> bool:
        first, _, last = self._run
        return (last.index - first.index + 1 >= self.params.still_frames
                and last.time - first.time >= self.params.still_s)

    def _classify(self, frame: Frame, g: np.ndarray) -> Cut | None:
        """The run of alike frames that ``frame`` (glance ``g``) makes long enough: what it shows."""
        first, first_g, _ = self._run
        if self._scene is None:  # the recording's first still scene
            self._run_kind, self._scene = "scene", (frame, g)
            return None
        pre, pre_g = self._scene
        diff = compare(pre_g, first_g, self.params)
        if diff.tutor:
            self._run_kind = "tutor"
            return None
        if not diff.changed:
            if self._moved_from is not None:
                self.spells.append(Spell(self._moved_from.time, first.time, "nothing"))
            self._run_kind, self._scene, self._moved_from = "scene", (frame, g), None
            return None
        areas = regions(diff, self.params)
        if len(areas) >= 3 and areas[2] >= self.params.second_object * areas[1]:
            raise RecordingError(f"{self.where}: two objects moved in one motion {_times(pre, first)}; "
                                 "demonstrate one object per motion")
        self.spells.append(Spell(pre.time, first.time, "operation"))
        self._run_kind, self._scene, self._moved_from = "new", (frame, g), None
        return Cut(pre, first, len(areas))

    def _end_run(self, before: Frame | None) -> None:
        """The run of alike frames ended at ``before`` (the next frame differs; None: the recording ended)."""
        if not self._run:
            return
        first, _, last = self._run
        if self._run_kind:
            self.spells.append(Spell(first.time, last.time, "tutor" if self._run_kind == "tutor" else "scene"))
        if self._run_kind in ("scene", "new") and before is not None:
            self._moved_from = before  # the last still frame: a motion begins after it

    def finish(self) -> list[str]:
        """After the last frame: warnings (a motion the recording ends in)."""
        if self._last is None:
            raise RecordingError(f"{self.where}: no frames")
        ended_still = self._run_kind in ("scene", "new")
        self._end_run(None)
        self._run, self._run_kind = [], ""
        if self._scene is None:
            raise RecordingError(f"{self.where}: never still for {self.params.still_s:g} s; no scene to start from")
        if not ended_still and self._moved_from is not None:
            self.warnings.append(f"{self.where}: the recording ends in a motion that began at "
                                 f"{self._moved_from.time:.1f} s, before the scene was still again; it is left out")
        return self.warnings

    def run(self, frames: Iterable[Frame], progress: Progress | None = None, total: int = 0) -> Iterator[Cut]:
        """Feed every frame of ``frames`` and finish: the operations, each as soon as the frames
        show it. ``progress`` is called with (frames read, ``total``) every ten frames."""
        n = 0
        for frame in frames:
            n += 1
            found = self.feed(frame)
            if progress is not None and total and (n % 10 == 0 or n == total):
                progress(min(n, total), total)
            if found is not None:
                yield found
        self.finish()
        if progress is not None and total and n != total:
            progress(total, total)


__all__ = ["Cut", "CutParams", "Cutter", "Difference", "Spell", "compare", "glance", "regions"]
