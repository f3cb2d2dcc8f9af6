"""Photo-like films made without the simulator: a tutor's hand and arm lay cards on a table.

:func:`card_film` writes a demonstration folder whose ``demo.json`` names a recording (an
``mp4`` file or a folder of numbered frames): the table, cards and camera of
:mod:`photos` (a perspective camera at a random pose, optionally a distorting lens), filmed at
10 frames a second. For each card the tutor's arm reaches in from beyond one edge of the
table, the hand pauses at the grasp, lifts and carries the card (which turns to its slot's
angle), pauses at the release and leaves; between operations the table is still for a moment,
and now and then the hand comes and goes, or hovers over a card, without moving anything.
Hand and arm are drawn in perspective at their heights, over the cards and markers they
pass; the frames have the camera's noise, a flicker of the light and a slight blur. The
ground truth (each card's pose before and after its operation) comes back beside the folder;
vsl sees only the frames and the calibration in ``demo.json``.

``python tests/films.py [--films N] [--out DIR]`` makes N films, cuts and learns each, and
prints one row per film: operations found against those shown, the worst pick or place error,
and the plan from a photograph of a new start against the moves that remain.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from photos import (BARREL, TABLE, TEXTURE_PX_PER_M, Camera, CardPose, CardSet, _card_to_table, _table_texture,
                    card_face, fiducial_corners, pose_errors, random_camera, scattered, slot)

FPS = 10.0
SKIN = (222, 176, 150)
SLEEVES = ((40, 52, 110), (120, 30, 40), (70, 70, 74), (30, 90, 60), (150, 120, 60))


@dataclass(frozen=True)
class Hand:
    """Where the hand is: its centre on the table (m), its height above it and the way it points."""

    x: float
    y: float
    h: float
    heading: float  # radians: the way the fingers point (from the shoulder)


class Filming:
    """One film's camera, table and cards, and how to draw a frame of them."""

    def __init__(self, seed: int, size: tuple[int, int], distortion: np.ndarray | None, n_cards: int):
        self.rng = np.random.default_rng([seed, 78])
        cv2.setRNGSeed(seed)  # the frames' noise (cv2.randn)
        self.camera = random_camera(self.rng, size, distortion)
        self.letters = list(self.rng.choice(list("ABCDEFGHJKLMNPRSTUVWXYZ"), n_cards, replace=False))
        self.faces = [card_face(letter, self.rng) for letter in self.letters]
        self.table = _table_texture(self.rng)
        side = int(self.rng.integers(0, 3))  # the tutor stands beyond the right, far or left edge
        self.shoulder = np.array([(0.62, self.rng.uniform(-0.1, 0.15)), (self.rng.uniform(-0.15, 0.15), 0.52),
                                  (-0.62, self.rng.uniform(-0.1, 0.15))][side] + (0.32,))
        self.sleeve = SLEEVES[int(self.rng.integers(0, len(SLEEVES)))]
        self.gradient = (self.rng.uniform(-0.06, 0.06), self.rng.uniform(-0.06, 0.06))
        self.blur, self.noise = self.rng.uniform(0.5, 0.9), self.rng.uniform(1.5, 3.5)
        # through a lens, the scene is drawn on a canvas wider than the frame (what the lens bends
        # into the frame's edges lies beyond it), then bent once per frame by maps made here
        self.view, self.maps = self.camera, None
        if distortion is not None:
            m = size[0] // 8
            K = self.camera.K.copy()
            K[0, 2] += m
            K[1, 2] += m
            self.view = Camera(K, self.camera.R, self.camera.C, (size[0] + 2 * m, size[1] + 2 * m))
            yy, xx = np.mgrid[0:size[1], 0:size[0]].astype(np.float32)
            und = cv2.undistortPoints(np.column_stack([xx.ravel(), yy.ravel()]).reshape(-1, 1, 2), self.camera.K,
                                      distortion, P=self.camera.K).reshape(size[1], size[0], 2)
            self.maps = (und[:, :, 0] + m, und[:, :, 1] + m)
        w, h = self.view.size
        x0, y0, x1, y1 = TABLE
        tex_to_table = np.array([[1 / TEXTURE_PX_PER_M, 0, x0], [0, -1 / TEXTURE_PX_PER_M, y1], [0, 0, 1.0]])
        self.background = cv2.warpPerspective(self.table, self.view.plane_homography(0.0) @ tex_to_table, (w, h),
                                              flags=cv2.INTER_LINEAR, borderValue=(120, 110, 100)).astype(np.float32)
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        self.light = 1 + self.gradient[0] * (xx / w - 0.5) + self.gradient[1] * (yy / h - 0.5)
        self._cards: dict = {}

    # -- drawing ------------------------------------------------------------------
    def _card(self, img: np.ndarray, k: int, pose: CardPose, height: float) -> None:
        """Draw card ``k`` at ``pose``, its face ``height`` above the table, into ``img`` (float32)."""
        w, h = self.view.size
        H = self.view.plane_homography(height) @ _card_to_table(pose)
        face = self.faces[k]
        fh, fw = face.shape[:2]
        corners = cv2.perspectiveTransform(np.array([[[0, 0]], [[fw, 0]], [[fw, fh]], [[0, fh]]], np.float64), H)
        x0, y0 = np.maximum(np.floor(corners.reshape(-1, 2).min(0)).astype(int) - 1, 0)
        x1, y1 = np.minimum(np.ceil(corners.reshape(-1, 2).max(0)).astype(int) + 2, [w, h])
        if x1 <= x0 or y1 <= y0:
            return
        T = np.array([[1, 0, -x0], [0, 1, -y0], [0, 0, 1.0]]) @ H  # into the box around it only
        size = (int(x1 - x0), int(y1 - y0))
        warped = cv2.warpPerspective(face, T, size, flags=cv2.INTER_LINEAR).astype(np.float32)
        a = cv2.warpPerspective(np.full((fh, fw), 255, np.uint8), T, size, flags=cv2.INTER_LINEAR)
        a = a.astype(np.float32)[:, :, None] / 255.0
        roi = img[y0:y1, x0:x1]
        roi *= 1 - a
        roi += warped * a

    def _resting(self, poses: list[CardPose], carried: int | None) -> np.ndarray:
        """The table with every card but the carried one (kept while they lie as they are)."""
        key = (carried, tuple((k, p.x, p.y, p.yaw) for k, p in enumerate(poses) if k != carried))
        if self._cards.get("key") != key:
            img = self.background.copy()
            for k, pose in enumerate(poses):
                if k != carried:
                    self._card(img, k, pose, 0.0015)
            self._cards.update(key=key, image=img)
        return self._cards["image"]

    def _pixels(self, points3: np.ndarray) -> np.ndarray:
        """Undistorted pixels of table-frame points (N, 3)."""
        K, R, C = self.view.K, self.view.R, self.view.C
        cam = (np.asarray(points3, float) - C) @ R.T
        uv = cam[:, :2] / cam[:, 2:3]
        return uv @ K[:2, :2].T + K[:2, 2]

    def _draw_hand(self, img: np.ndarray, hand: Hand) -> None:
        c, s = math.cos(hand.heading), math.sin(hand.heading)
        fwd, side = np.array([c, s]), np.array([-s, c])
        centre = np.array([hand.x, hand.y])
        wrist = centre - 0.05 * fwd
        shoulder = self.shoulder
        # the sleeve: from the shoulder, beyond the view, to the wrist
        along = wrist - shoulder[:2]
        across = np.array([-along[1], along[0]]) / (np.linalg.norm(along) + 1e-9)
        arm = [np.r_[shoulder[:2] + 0.06 * across, shoulder[2]], np.r_[wrist + 0.037 * across, hand.h + 0.02],
               np.r_[wrist - 0.037 * across, hand.h + 0.02], np.r_[shoulder[:2] - 0.06 * across, shoulder[2]]]
        shade = np.array(self.sleeve, np.float32)
        cv2.fillPoly(img, [np.round(self._pixels(np.array(arm))).astype(np.int32)], shade.tolist(), cv2.LINE_AA)
        # the palm, then four fingers and a thumb
        ring = [centre + 0.045 * math.cos(a) * fwd + 0.04 * math.sin(a) * side for a in np.linspace(0, 2 * math.pi, 20)]
        palm = self._pixels(np.column_stack([np.array(ring), np.full(len(ring), hand.h + 0.012)]))
        cv2.fillPoly(img, [np.round(palm).astype(np.int32)], SKIN, cv2.LINE_AA)
        for k, (off, length) in enumerate(((-0.027, 0.065), (-0.009, 0.075), (0.009, 0.072), (0.027, 0.06))):
            a, b = centre + 0.03 * fwd + off * side, centre + (0.03 + length) * fwd + 1.3 * off * side
            self._finger(img, a, b, hand.h + 0.008, 0.0085)
        self._finger(img, centre - 0.01 * fwd + 0.04 * side, centre + 0.035 * fwd + 0.07 * side, hand.h + 0.01, 0.01)

    def _finger(self, img: np.ndarray, a: np.ndarray, b: np.ndarray, h: float, radius: float) -> None:
        pa, pb = self._pixels(np.array([np.r_[a, h], np.r_[b, h]]))
        scale = np.linalg.norm(self._pixels(np.array([np.r_[a, h], np.r_[a + [radius, 0], h]]))[1] - pa)
        cv2.line(img, tuple(np.round(pa).astype(int)), tuple(np.round(pb).astype(int)), tuple(int(v * 0.96) for v in SKIN),
                 max(2, int(round(2 * scale))), cv2.LINE_AA)

    def frame(self, poses: list[CardPose], hand: Hand | None = None, carried: int | None = None) -> np.ndarray:
        """What the camera sees: the table, the cards (the carried one at the hand's height), the
        hand and arm, then light with a flicker, blur and noise; RGB uint8."""
        img = self._resting(poses, carried if hand is not None else None).copy()
        if carried is not None and hand is not None:
            self._card(img, carried, poses[carried], hand.h - 0.004)
        if hand is not None:
            self._draw_hand(img, hand)
        flicker = 1 + self.rng.uniform(-0.025, 0.025)
        out = cv2.GaussianBlur(img * (self.light * flicker)[:, :, None], (0, 0), self.blur)
        noise = np.empty_like(out)
        cv2.randn(noise, 0.0, self.noise)
        out = np.clip(out + noise, 0, 255).astype(np.uint8)
        return out if self.maps is None else cv2.remap(out, *self.maps, cv2.INTER_LINEAR)


# ============================================================================ the tutor's script

def _ease(n: int) -> np.ndarray:
    t = np.linspace(0, 1, n + 1)[1:]
    return 0.5 - 0.5 * np.cos(math.pi * t)


class Script:
    """The tutor's motions, written frame by frame to ``sink`` (a callable taking RGB frames)."""

    def __init__(self, filming: Filming, poses: list[CardPose], sink):
        self.f, self.poses, self.sink = filming, poses, sink
        self.rng = filming.rng
        self.count = 0
        self.hand: Hand | None = None

    def _emit(self, carried: int | None = None) -> None:
        self.sink(self.f.frame(self.poses, self.hand, carried))
        self.count += 1

    def still(self, n: int) -> None:
        self.hand = None
        for _ in range(n):
            self._emit()

    def _heading(self, x: float, y: float) -> float:
        return math.atan2(y - self.f.shoulder[1], x - self.f.shoulder[0])

    def _outside(self, x: float, y: float) -> Hand:
        """The hand beyond the view, on the way from the shoulder to (x, y)."""
        s = self.f.shoulder
        return Hand(s[0] + 0.12 * (x - s[0]), s[1] + 0.12 * (y - s[1]), 0.22, self._heading(x, y))

    def go(self, x: float, y: float, h: float, n: int, carried: int | None = None, turn_to: float | None = None) -> None:
        start = self.hand or self._outside(x, y)
        yaw0 = self.poses[carried].yaw if carried is not None else 0.0
        for t in _ease(n):
            hx, hy = start.x + t * (x - start.x), start.y + t * (y - start.y)
            self.hand = Hand(hx, hy, start.h + t * (h - start.h), self._heading(hx, hy))
            if carried is not None:
                yaw = yaw0 + t * (turn_to - yaw0) if turn_to is not None else yaw0
                self.poses[carried] = CardPose(hx, hy, yaw)
            self._emit(carried)

    def pause(self, n: int, carried: int | None = None) -> None:
        """The hand held still (a tremor of a fraction of a millimetre)."""
        base = self.hand
        for _ in range(n):
            jx, jy = self.rng.normal(0, 0.0003, 2)
            self.hand = Hand(base.x + jx, base.y + jy, base.h, base.heading)
            self._emit(carried)
        self.hand = base

    def leave(self, n: int) -> None:
        out = self._outside(self.hand.x, self.hand.y)
        self.go(out.x, out.y, out.h, n)
        self.hand = None

    def operation(self, k: int, to: CardPose) -> None:
        card = self.poses[k]
        r = self.rng
        self.go(card.x, card.y, 0.09, int(r.integers(7, 11)))
        self.go(card.x, card.y, 0.012, 3)
        self.pause(int(r.integers(4, 7)), carried=None)  # the grasp
        self.go(card.x, card.y, 0.05, 3, carried=k)
        target = to.yaw + 2 * math.pi * round((card.yaw - to.yaw) / (2 * math.pi))  # the short way round
        self.go(to.x, to.y, 0.05, int(r.integers(8, 12)), carried=k, turn_to=target)
        self.poses[k] = CardPose(to.x, to.y, target)
        self.go(to.x, to.y, 0.0055, 3, carried=k)
        self.poses[k] = to
        self.pause(int(r.integers(4, 7)))  # the release
        self.go(to.x, to.y, 0.09, 3)
        self.leave(int(r.integers(6, 10)))

    def idle(self) -> None:
        """The hand comes over a card, hovers, and goes: nothing moves."""
        card = self.poses[int(self.rng.integers(0, len(self.poses)))]
        self.go(card.x + 0.03, card.y - 0.02, 0.07, int(self.rng.integers(6, 9)))
        self.pause(int(self.rng.integers(3, 6)))
        self.leave(int(self.rng.integers(5, 8)))


# ============================================================================ the film on disk

@dataclass
class FilmSet(CardSet):
    """A generated film (its folder, camera, cards and truth, as :class:`photos.CardSet`)."""

    frames: int = 0
    video: str = ""
    idle: int = 0  # motions that moved nothing


class _Writer:
    def __init__(self, folder: Path, video: str, size: tuple[int, int]):
        self.folder, self.video, self.n = folder, video, 0
        if video.endswith("/"):
            (folder / video).mkdir(parents=True, exist_ok=True)
            self.writer = None
        else:
            self.writer = cv2.VideoWriter(str(folder / video), cv2.VideoWriter_fourcc(*"mp4v"), FPS, size)

    def __call__(self, rgb: np.ndarray) -> None:
        bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
        if self.writer is None:
            cv2.imwrite(str(self.folder / self.video / f"{self.n:05d}.png"), bgr, [cv2.IMWRITE_PNG_COMPRESSION, 1])
        else:
            self.writer.write(bgr)
        self.n += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


def card_film(folder: Path, seed: int, n_cards: int = 4, size: tuple[int, int] = (1280, 960),
              distortion: np.ndarray | None = None, video: str = "tutor.mp4") -> FilmSet:
    """Write a filmed demonstration of ``n_cards`` cards laid into their slots; see the module docstring."""
    filming = Filming(seed, size, distortion, n_cards)
    rng = filming.rng
    poses = scattered(rng, n_cards)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    writer = _Writer(folder, video, size)
    script = Script(filming, poses, writer)
    truth, idle = [], 0
    try:
        script.still(int(rng.integers(5, 9)))
        for k in range(n_cards):
            if rng.random() < 0.35:
                script.idle()
                script.still(int(rng.integers(4, 7)))
                idle += 1
            before = poses[k]
            script.operation(k, slot(k))
            truth.append({"card": k, "pre": before, "post": slot(k)})
            script.still(int(rng.integers(4, 8)))
    finally:
        writer.close()
    corners = fiducial_corners()
    image_points = filming.camera.project(corners) + rng.normal(0, 0.15, (len(corners), 2))
    calibration = {"image_points": image_points.tolist(), "table_points": corners.tolist()}
    if distortion is not None:
        K = filming.camera.K
        calibration["intrinsics"] = {"fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2], "width": size[0],
                                     "height": size[1], "distortion": [float(d) for d in distortion]}
    manifest = {"format": "vsl-demonstration/1", "calibration": calibration, "video": video,
                "source": {"generator": "tests/films.py", "seed": seed, "cards": filming.letters}}
    if video.endswith("/"):
        manifest["fps"] = FPS
    (folder / "demo.json").write_text(json.dumps(manifest, indent=1))
    return FilmSet(folder, filming.camera, filming.letters, truth, filming.faces, filming.table, frames=writer.n, video=video,
                   idle=idle)


# ============================================================================ scoring

def score_film(folder: Path, seed: int, n_cards: int = 4, distortion: np.ndarray | None = None,
               video: str = "tutor.mp4", planner: str = "fast-downward") -> dict:
    """Film, cut and learn one set, then photograph a new start and plan: one row of :func:`main`."""
    import tempfile

    from vsl.cli.main import main as vsl

    film = card_film(folder, seed, n_cards, distortion=distortion, video=video)
    import vsl as api

    learned = api.learn_folder(folder)  # cuts the film, writes op01_pre.png ... into the folder
    manifest = json.loads((Path(folder) / "demo.json").read_text())
    mm, deg = pose_errors(film, learned)
    rng = np.random.default_rng([seed, 99])
    placed = int(rng.integers(0, n_cards))
    photo, _ = film.world_photo(placed, rng)
    world = Path(folder) / "world.png"
    cv2.imwrite(str(world), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    pddl, plan = Path(folder) / "pddl", Path(folder) / "plan.json"
    with tempfile.TemporaryFile("w+") as quiet:
        import contextlib

        with contextlib.redirect_stdout(quiet):
            ok = vsl(["pddl", str(folder), "--world", str(world), "--out", str(pddl)]) == 0
            ok = ok and vsl(["plan", str(pddl / "domain.pddl"), str(pddl / "problem.pddl"), "--planner", planner,
                             "--timeout", "120",
                             "--json", str(plan)]) == 0
    steps = json.loads(plan.read_text())["length"] if ok and plan.is_file() else -1
    return {"seed": seed, "video": video, "lens": distortion is not None, "frames": film.frames, "idle": film.idle,
            "shown": n_cards, "found": len(manifest["operations"]), "worst_mm": mm, "worst_deg": deg,
            "placed": placed, "plan": steps, "remaining": n_cards - placed}


def good(r: dict) -> bool:
    return (r["found"] == r["shown"] and r["worst_mm"] <= 5.0 and r["worst_deg"] <= 3.0
            and r["plan"] == r["remaining"])


def main(argv: list[str] | None = None) -> int:
    """``python tests/films.py [--films N] [--out DIR]``: N films (every other one through a
    distorting lens, every other pair as numbered frames rather than mp4), each cut, learned and
    planned for; a row per film and the count that met every goal."""
    import argparse
    import tempfile

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--films", type=int, default=10)
    p.add_argument("--cards", type=int, default=4)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="vsl-films-"))
    rows = []
    print("| film | recording | lens | frames | idle reaches | operations shown | found | worst mm | worst deg "
          "| in place | plan | moves left |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for seed in range(args.films):
        video = "frames/" if seed % 4 >= 2 else "tutor.mp4"
        r = score_film(out / f"film{seed:02d}", seed, args.cards, BARREL if seed % 2 else None, video)
        rows.append(r)
        print(f"| {seed} | {video} | {'barrel' if r['lens'] else 'none'} | {r['frames']} | {r['idle']} | {r['shown']} "
              f"| {r['found']} | {r['worst_mm']:.2f} | {r['worst_deg']:.2f} | {r['placed']} | {r['plan']} "
              f"| {r['remaining']} |", flush=True)
    n = sum(good(r) for r in rows)
    print(f"{n} of {len(rows)} films: exactly the operations shown found, picks and places within 5 mm and 3 deg, "
          f"the plan from a new photograph the moves left")
    return 0 if n == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
