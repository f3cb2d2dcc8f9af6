"""Photo-like demonstrations made without the simulator: a scripted camera over a table.

:func:`card_demonstration` writes a ``vsl-demonstration/1`` folder in which a tutor lays
distinct cards of one size and one style (white, a black frame, a letter and doodles of
its own on each) into slots along a dark L-shaped baseline, one card an operation, as
photographs would show it: a perspective camera at a random pose, lighting that changes
from shot to shot, blur, sensor noise, and optionally lens distortion. The ground truth
(every card's pose before and after each operation) comes back beside the folder, for
the test to score; vsl sees only the images and the calibration in ``demo.json``.

The camera is a pinhole ``K [R | -R C]``; the plane ``z = h`` of the table frame maps to
the image by the homography ``K R [e1, e2, h e3 - C]``. Table coordinates are metres.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

TABLE = (-0.40, -0.30, 0.40, 0.30)  # x0, y0, x1, y1 of the drawn table (m)
TEXTURE_PX_PER_M = 1000.0  # table texture resolution
CARD = (0.055, 0.075)  # width, length of every card (m)
CARD_PX_PER_M = 4000.0
SLOT_PITCH = 0.085  # slots along the baseline (m)
FIDUCIAL_CENTRES = ((-0.33, -0.235), (0.33, -0.235), (0.33, 0.235), (-0.33, 0.235))
FIDUCIAL_SIDE = 0.05


@dataclass(frozen=True)
class CardPose:
    x: float
    y: float
    yaw: float  # radians; the card's long side along +y at yaw 0


@dataclass(frozen=True)
class Camera:
    K: np.ndarray
    R: np.ndarray  # world to camera
    C: np.ndarray  # camera centre in the table frame
    size: tuple[int, int]  # width, height
    distortion: np.ndarray | None = None  # OpenCV k1, k2, p1, p2, k3

    def plane_homography(self, h: float = 0.0) -> np.ndarray:
        """Table plane z = h (x, y in metres) to undistorted image pixels."""
        M = np.column_stack([self.R[:, 0], self.R[:, 1], self.R @ (np.array([0.0, 0.0, h]) - self.C)])
        H = self.K @ M
        return H / H[2, 2]

    def project(self, xy: np.ndarray, h: float = 0.0) -> np.ndarray:
        """Pixels (N, 2) of table points (N, 2) at height ``h``, with the lens's distortion."""
        pts = cv2.perspectiveTransform(np.asarray(xy, np.float64).reshape(-1, 1, 2), self.plane_homography(h))
        return self.distort_points(pts.reshape(-1, 2))

    def distort_points(self, pixels: np.ndarray) -> np.ndarray:
        if self.distortion is None:
            return pixels
        K = self.K
        norm = (pixels - K[:2, 2]) / np.array([K[0, 0], K[1, 1]])
        pts3 = np.column_stack([norm, np.ones(len(norm))])
        out, _ = cv2.projectPoints(pts3, np.zeros(3), np.zeros(3), K, self.distortion)
        return out.reshape(-1, 2)


def random_camera(rng: np.random.Generator, size: tuple[int, int] = (1280, 960),
                  distortion: np.ndarray | None = None) -> Camera:
    """A camera about a metre above the table, looking down at it with a tilt of 8-18
    degrees from a random side, its focal length and roll a little different each time."""
    w, h = size
    f = rng.uniform(1.02, 1.12) * w
    K = np.array([[f, 0, w / 2 - 0.5 + rng.uniform(-8, 8)], [0, f, h / 2 - 0.5 + rng.uniform(-8, 8)], [0, 0, 1.0]])
    tilt, heading = math.radians(rng.uniform(8, 18)), rng.uniform(-math.pi, math.pi)
    height = rng.uniform(0.88, 0.98)
    target = np.array([rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), 0.0])
    back = height * math.tan(tilt)
    C = target + np.array([back * math.cos(heading), back * math.sin(heading), height])
    z = target - C
    z /= np.linalg.norm(z)
    # image x along the table's x, as far as the tilt lets it, then a small roll
    x = np.array([1.0, 0.0, 0.0]) - z * z[0]
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    roll = math.radians(rng.uniform(-6, 6))
    x, y = math.cos(roll) * x + math.sin(roll) * y, -math.sin(roll) * x + math.cos(roll) * y
    return Camera(K, np.vstack([x, y, z]), C, size, distortion)


# ============================================================================ the scene

def _table_texture(rng: np.random.Generator) -> np.ndarray:
    """A light wooden-looking table with the fiducials and the L-shaped baseline drawn on it."""
    x0, y0, x1, y1 = TABLE
    w, h = int((x1 - x0) * TEXTURE_PX_PER_M), int((y1 - y0) * TEXTURE_PX_PER_M)
    base = np.array([214, 204, 186], np.float32) + rng.uniform(-10, 10, 3)
    grain = cv2.resize(rng.normal(0, 1, (h // 40, w // 8)).astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)
    fine = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 1.2)
    img = base[None, None, :] + (5.0 * grain + 2.5 * fine)[:, :, None]
    img = np.clip(img, 0, 255).astype(np.uint8)

    def px(x, y):
        return int(round((x - x0) * TEXTURE_PX_PER_M)), int(round((y1 - y) * TEXTURE_PX_PER_M))

    for k, (cx, cy) in enumerate(FIDUCIAL_CENTRES):
        s = FIDUCIAL_SIDE / 2
        cv2.rectangle(img, px(cx - s, cy + s), px(cx + s, cy - s), (250, 250, 250), -1)
        cells = np.random.default_rng(100 + k).integers(0, 2, (5, 5))
        cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 1
        c = 0.7 * s
        for i in range(5):
            for j in range(5):
                if cells[i, j]:
                    a = (cx - c + 2 * c * j / 5, cy + c - 2 * c * i / 5)
                    b = (cx - c + 2 * c * (j + 1) / 5, cy + c - 2 * c * (i + 1) / 5)
                    cv2.rectangle(img, px(*a), px(b[0] - 1e-4, b[1] + 1e-4), (20, 20, 20), -1)
    # the baseline: a dark L, its corner at (-0.25, -0.16)
    cv2.rectangle(img, px(-0.262, 0.10), px(-0.25, -0.172), (38, 38, 42), -1)
    cv2.rectangle(img, px(-0.262, -0.16), px(0.16, -0.172), (38, 38, 42), -1)
    return img


def fiducial_corners() -> np.ndarray:
    s = FIDUCIAL_SIDE / 2
    return np.array([(cx + dx, cy + dy) for cx, cy in FIDUCIAL_CENTRES
                     for dx, dy in ((-s, -s), (s, -s), (s, s), (-s, s))])


def card_face(letter: str, rng: np.random.Generator) -> np.ndarray:
    """A white card with a black frame, a large letter and doodles of its own."""
    w, h = int(CARD[0] * CARD_PX_PER_M), int(CARD[1] * CARD_PX_PER_M)
    img = np.full((h, w, 3), 246, np.uint8)
    t = int(0.004 * CARD_PX_PER_M)
    cv2.rectangle(img, (0, 0), (w - 1, h - 1), (15, 15, 15), t * 2)
    cv2.putText(img, letter, (int(0.22 * w), int(0.62 * h)), cv2.FONT_HERSHEY_SIMPLEX, 4.2, (10, 10, 10), 14,
                cv2.LINE_AA)
    for _ in range(int(rng.integers(4, 8))):
        kind = rng.integers(0, 3)
        p = (int(rng.uniform(0.12, 0.88) * w), int(rng.uniform(0.08, 0.92) * h))
        if kind == 0:
            cv2.circle(img, p, int(rng.uniform(6, 18)), (20, 20, 20), int(rng.integers(2, 5)), cv2.LINE_AA)
        elif kind == 1:
            q = (p[0] + int(rng.uniform(-40, 40)), p[1] + int(rng.uniform(-40, 40)))
            cv2.line(img, p, q, (20, 20, 20), int(rng.integers(2, 5)), cv2.LINE_AA)
        else:
            pts = np.array([(p[0] + int(rng.uniform(-25, 25)), p[1] + int(rng.uniform(-25, 25))) for _ in range(4)])
            cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, (20, 20, 20), int(rng.integers(2, 4)), cv2.LINE_AA)
    return img


def printed_face(letter: str, rng: np.random.Generator) -> np.ndarray:
    """A card printed in colour: a ground of its own (unlike the table's: a card the colour of
    the table is hardly seen to move), a border of another colour (as wide as a side a few
    centimetres tall would look), a coloured letter, discs and rings."""
    w, h = int(CARD[0] * CARD_PX_PER_M), int(CARD[1] * CARD_PX_PER_M)

    def colour() -> tuple[int, int, int]:
        return tuple(int(c) for c in rng.integers(0, 256, 3))

    ground = rng.integers(60, 250, 3)
    while np.linalg.norm(ground - np.array([214, 204, 186])) < 90:
        ground = rng.integers(60, 250, 3)
    img = np.full((h, w, 3), ground, np.uint8)
    t = int(rng.uniform(0.002, 0.007) * CARD_PX_PER_M)
    cv2.rectangle(img, (0, 0), (w - 1, h - 1), colour(), t * 2)
    cv2.putText(img, letter, (int(0.22 * w), int(0.62 * h)), cv2.FONT_HERSHEY_SIMPLEX, 4.2, colour(), 14, cv2.LINE_AA)
    for _ in range(int(rng.integers(3, 6))):
        p = (int(rng.uniform(0.12, 0.88) * w), int(rng.uniform(0.08, 0.92) * h))
        cv2.circle(img, p, int(rng.uniform(6, 30)), colour(), -1 if rng.random() < 0.5 else 3, cv2.LINE_AA)
    for _ in range(int(rng.integers(4, 8))):  # and strokes, as doodled on the framed cards
        pts = np.array([(rng.uniform(0.1, 0.9) * w, rng.uniform(0.08, 0.92) * h) for _ in range(int(rng.integers(2, 5)))])
        cv2.polylines(img, [pts.astype(np.int32).reshape(-1, 1, 2)], False, colour(), int(rng.integers(2, 5)), cv2.LINE_AA)
    return img


STYLES = {"framed": card_face, "printed": printed_face}


def _card_to_table(pose: CardPose) -> np.ndarray:
    """Card face pixels (u right, v down) to table metres."""
    w, h = CARD
    s = 1.0 / CARD_PX_PER_M
    # face pixel -> card frame (centred, y up) -> table
    A = np.array([[s, 0, -w / 2], [0, -s, h / 2], [0, 0, 1.0]])
    c, n = math.cos(pose.yaw), math.sin(pose.yaw)
    T = np.array([[c, -n, pose.x], [n, c, pose.y], [0, 0, 1.0]])
    return T @ A


@dataclass
class Shot:
    """How one photograph differs from the others: lighting, blur, noise."""

    gain: float
    gradient: tuple[float, float]
    blur: float
    noise: float


def random_shot(rng: np.random.Generator) -> Shot:
    return Shot(rng.uniform(0.9, 1.08), (rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08)), rng.uniform(0.5, 1.1),
                rng.uniform(2.0, 4.5))


def photograph(camera: Camera, table: np.ndarray, faces: list[np.ndarray], poses: list[CardPose], shot: Shot,
               rng: np.random.Generator, thickness: float = 0.0015) -> np.ndarray:
    """What the camera sees: the table, then each card's top face at its height, then light,
    blur and noise; RGB uint8."""
    w, h = camera.size
    x0, y0, x1, y1 = TABLE
    tex_to_table = np.array([[1 / TEXTURE_PX_PER_M, 0, x0], [0, -1 / TEXTURE_PX_PER_M, y1], [0, 0, 1.0]])
    img = cv2.warpPerspective(table, camera.plane_homography(0.0) @ tex_to_table, (w, h), flags=cv2.INTER_LINEAR,
                              borderValue=(120, 110, 100))
    for face, pose in zip(faces, poses):
        H = camera.plane_homography(thickness) @ _card_to_table(pose)
        warped = cv2.warpPerspective(face, H, (w, h), flags=cv2.INTER_LINEAR)
        mask = cv2.warpPerspective(np.full(face.shape[:2], 255, np.uint8), H, (w, h), flags=cv2.INTER_LINEAR)
        # a soft shadow on the table beside the card
        shadow = cv2.GaussianBlur(cv2.warpAffine(mask, np.float32([[1, 0, 3], [0, 1, 4]]), (w, h)), (0, 0), 3)
        img = (img * (1 - 0.25 * shadow[:, :, None] / 255.0)).astype(np.uint8)
        a = mask[:, :, None].astype(np.float32) / 255.0
        img = (img * (1 - a) + warped * a).astype(np.uint8)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    light = shot.gain * (1 + shot.gradient[0] * (xx / w - 0.5) + shot.gradient[1] * (yy / h - 0.5))
    out = img.astype(np.float32) * light[:, :, None]
    out = cv2.GaussianBlur(out, (0, 0), shot.blur)
    out += rng.normal(0, shot.noise, out.shape)
    out = np.clip(out, 0, 255).astype(np.uint8)
    return distort_image(out, camera) if camera.distortion is not None else out


def distort_image(img: np.ndarray, camera: Camera) -> np.ndarray:
    """The image a lens with ``camera.distortion`` would give of the undistorted ``img``."""
    w, h = camera.size
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    # for each distorted pixel, where it comes from in the undistorted image
    und = cv2.undistortPoints(np.column_stack([xx.ravel(), yy.ravel()]).reshape(-1, 1, 2), camera.K,
                              camera.distortion, P=camera.K).reshape(h, w, 2)
    return cv2.remap(img, und[:, :, 0], und[:, :, 1], cv2.INTER_LINEAR, borderValue=(120, 110, 100))


# ============================================================================ the demonstration

def slot(k: int) -> CardPose:
    """The k-th slot along the baseline (0 at its corner), cards upright."""
    return CardPose(-0.2 + k * SLOT_PITCH, -0.105, 0.0)


def scattered(rng: np.random.Generator, n: int, avoid: list[CardPose] = ()) -> list[CardPose]:
    """``n`` card poses at random on the free table, none overlapping each other or ``avoid``."""
    poses: list[CardPose] = []
    tries = 0
    while len(poses) < n:
        tries += 1
        if tries > 20000:
            raise RuntimeError("no room for the cards")
        p = CardPose(rng.uniform(-0.2, 0.24), rng.uniform(0.0, 0.17), rng.uniform(-math.pi, math.pi))
        if all(math.hypot(p.x - q.x, p.y - q.y) > 0.1 for q in [*poses, *avoid]):
            poses.append(p)
    return poses


def laid_anywhere(rng: np.random.Generator, n: int, avoid: list[CardPose] = ()) -> list[CardPose]:
    """``n`` places in a row below the scattered cards, each a little off the row and at any turn:
    farther apart than a card's diagonal, from each other and from ``avoid`` (none put on another),
    and clear of the baseline (a card over it hides the landmark's look, which is not what
    these sets are about)."""
    out: list[CardPose] = []
    for k in range(n):
        for _ in range(2000):
            p = CardPose(-0.2 + k * 0.105 + rng.uniform(-0.004, 0.004), rng.uniform(-0.11, -0.06),
                         rng.uniform(-math.pi, math.pi))
            if all(math.hypot(p.x - q.x, p.y - q.y) > 0.095 for q in avoid):
                break
        else:
            raise RuntimeError("no room for the cards")
        out.append(p)
    return out


@dataclass
class CardSet:
    """A generated demonstration and what really happened in it."""

    folder: Path
    camera: Camera
    letters: list[str]
    truth: list[dict]  # per operation: card index, pose before and after
    faces: list[np.ndarray]
    table: np.ndarray
    places: list[CardPose] | None = None  # where the tutor put each card (None: the slots)

    def world_photo(self, placed: int, rng: np.random.Generator) -> tuple[np.ndarray, list[CardPose]]:
        """A new photograph in which the first ``placed`` cards lie where the tutor put them and
        the others lie about the table at random, off every place (another light, blur and noise)."""
        places = self.places or [slot(k) for k in range(len(self.letters))]
        done = places[:placed]
        poses = done + scattered(rng, len(self.letters) - placed, places)  # none on a place still to fill
        return photograph(self.camera, self.table, self.faces, poses, random_shot(rng), rng), poses


def card_demonstration(folder: Path, seed: int, n_cards: int = 4, size: tuple[int, int] = (1280, 960),
                       distortion: np.ndarray | None = None, style: str = "framed", anywhere: bool = False,
                       intrinsics: bool = False) -> CardSet:
    """Write a demonstration folder of ``n_cards`` distinct cards laid into their slots; see the
    module docstring. With ``distortion`` (OpenCV's k1, k2, p1, p2[, k3]) the images are those
    of a lens with these coefficients, and ``demo.json`` gives them with the intrinsics (and
    with ``intrinsics``, the intrinsics without a lens too). ``style`` is one of :data:`STYLES`;
    ``anywhere`` puts the cards at places of their own (:func:`laid_anywhere`) instead of the slots."""
    rng = np.random.default_rng([seed, 77])
    camera = random_camera(rng, size, distortion)
    letters = list(rng.choice(list("ABCDEFGHJKLMNPRSTUVWXYZ"), n_cards, replace=False))
    faces = [STYLES[style](letter, rng) for letter in letters]
    table = _table_texture(rng)
    poses = scattered(rng, n_cards)
    places = laid_anywhere(rng, n_cards, poses) if anywhere else None
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    ops, truth = [], []
    for k in range(n_cards):
        pre = list(poses)
        poses[k] = places[k] if places else slot(k)
        for name, state in (("pre", pre), ("post", poses)):
            image = photograph(camera, table, faces, state, random_shot(rng), rng)
            cv2.imwrite(str(folder / f"op{k + 1:02d}_{name}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        ops.append({"pre": f"op{k + 1:02d}_pre.png", "post": f"op{k + 1:02d}_post.png"})
        truth.append({"card": k, "pre": pre[k], "post": poses[k]})
    corners = fiducial_corners()
    image_points = camera.project(corners) + rng.normal(0, 0.15, (len(corners), 2))
    calibration = {"image_points": image_points.tolist(), "table_points": corners.tolist()}
    if distortion is not None or intrinsics:
        K = camera.K
        calibration["intrinsics"] = {"fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2], "width": size[0],
                                     "height": size[1]}
        if distortion is not None:
            calibration["intrinsics"]["distortion"] = [float(d) for d in distortion]
    manifest = {"format": "vsl-demonstration/1", "calibration": calibration, "operations": ops,
                "source": {"generator": "tests/photos.py", "seed": seed, "cards": letters, "style": style}}
    (folder / "demo.json").write_text(json.dumps(manifest, indent=1))
    return CardSet(folder, camera, letters, truth, faces, table, places)


# ============================================================================ scoring

BARREL = np.array([-0.22, 0.07, 0.001, -0.001])  # a visibly barrel-distorting lens
PINCUSHION = np.array([0.16, -0.04, -0.001, 0.001])  # and one that pincushions


def _angle_error(a: float, b: float, period: float) -> float:
    return abs((a - b + period / 2) % period - period / 2)


def pose_errors(card_set: CardSet, learned) -> tuple[float, float]:
    """The worst position (mm) and angle (degrees) error of the learned picks and places against
    the truth. A card's footprint is a rectangle, its long side seen modulo 180 degrees."""
    worst_mm = worst_deg = 0.0
    for op, t in zip(learned.operations, card_set.truth):
        for seen, true in ((op.pick, t["pre"]), (op.place, t["post"])):
            worst_mm = max(worst_mm, 1000 * math.hypot(seen.centre[0] - true.x, seen.centre[1] - true.y))
            worst_deg = max(worst_deg, math.degrees(_angle_error(seen.yaw, true.yaw + math.pi / 2, math.pi)))
    return worst_mm, worst_deg


def score_set(folder: Path, seed: int, n_cards: int = 4, distortion: np.ndarray | None = None,
              planner: str = "fast-downward") -> dict:
    """Generate one set, learn it, type it, and plan from a new photograph with some cards
    already in place: the numbers of one row of :func:`main`'s table."""
    import vsl
    from symbolic.api import pddl_for_image
    from symbolic.learn import build_model
    from symbolic.planning import plan

    card_set = card_demonstration(folder, seed, n_cards, distortion=distortion)
    learned = vsl.learn_folder(folder)
    mm, deg = pose_errors(card_set, learned)
    model = build_model(learned)
    objects = [i for i in model.instances if i.kind == "object"]
    rng = np.random.default_rng([seed, 99])
    placed = int(rng.integers(0, n_cards))
    photo, _ = card_set.world_photo(placed, rng)
    if distortion is not None:  # what vsl pddl --world does with a photograph from the demonstration's camera
        from vsl.camera.lens import folder_lens

        photo = folder_lens(folder).undistort_rgb(photo)
    texts = pddl_for_image(model, photo)
    texts.write(Path(folder) / "pddl")
    result = plan((Path(folder) / "pddl" / "domain.pddl", Path(folder) / "pddl" / "problem.pddl"), planner, 60.0)
    return {"seed": seed, "cards": n_cards, "lens": distortion is not None, "worst_mm": mm, "worst_deg": deg,
            "types": len({i.type for i in objects}), "objects": len(objects), "placed": placed,
            "plan": result.length, "solved": result.status.name, "remaining": n_cards - placed}


def _vsl(*argv: str) -> tuple[int, str, str]:
    """Run a ``vsl`` command line in this process: its exit code, standard output and error."""
    import contextlib
    import io

    from vsl.cli.main import main as vsl_main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = vsl_main(list(argv))
    return code, out.getvalue(), err.getvalue()


LENSES = {"none": None, "barrel": BARREL, "pincushion": PINCUSHION}


def flat_set(folder: Path, seed: int, lens: str = "none", n_cards: int = 4, style: str = "printed",
             markers: bool = True, card_mm: float = 1.5) -> dict:
    """One set of flat cards printed in colour, put down anywhere, the camera's intrinsics known
    (and its lens, one of :data:`LENSES`), no depth, every image calibrated from the printed
    marker sheet it shows (:func:`marker_photos.sheet_card_demonstration`; ``markers=False``: from
    the points :func:`card_demonstration` gives instead): the worst learned pick or place against
    the truth, the thicknesses learned and what said so, then a photograph of a new start (some
    cards already down) through ``vsl pddl DEMO --world`` and ``vsl plan``: the plan's length
    against the moves that remain. ``card_mm``: how thick the cards are (with the marker sheet)."""
    import vsl

    if markers:
        from marker_photos import sheet_card_demonstration

        card_set = sheet_card_demonstration(folder, seed, n_cards, distortion=LENSES[lens], intrinsics=True,
                                            style=style, anywhere=True, card_thickness=card_mm / 1000)
    else:
        card_set = card_demonstration(folder, seed, n_cards, distortion=LENSES[lens], style=style, anywhere=True,
                                      intrinsics=True)
    learned = vsl.learn_folder(folder)
    mm, deg = pose_errors(card_set, learned)
    rng = np.random.default_rng([seed, 99])
    placed = int(rng.integers(0, n_cards))
    photo, _ = card_set.world_photo(placed, rng)  # as the camera took it, through its lens
    cv2.imwrite(str(Path(folder) / "world.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    row = {"seed": seed, "lens": lens, "markers": markers, "worst_mm": mm, "worst_deg": deg,
           "thickness_mm": [round(1000 * op.thickness, 1) for op in learned.operations],
           # (getattr: a checkout from before thicknesses said how well they are known runs this too)
           "thickness_sd_mm": [round(1000 * (getattr(op, "thickness_sd", None) or 0.0), 1) for op in learned.operations],
           "thickness_from": [getattr(op, "thickness_from", "?") for op in learned.operations],
           "placed": placed, "remaining": n_cards - placed, "plan": None, "why": ""}
    pddl = Path(folder) / "pddl"
    code, _, err = _vsl("pddl", str(folder), "--world", str(Path(folder) / "world.png"), "--out", str(pddl))
    if code != 0:
        return {**row, "why": err.strip()}
    code, out, err = _vsl("plan", str(pddl / "domain.pddl"), str(pddl / "problem.pddl"), "--timeout", "60",
                          "--json", "-")
    if code != 0:
        return {**row, "why": err.strip()}
    return {**row, "plan": int(json.loads(out)["length"])}


def flat_ok(r: dict, mm: float = 2.0, deg: float = 1.0) -> bool:
    """Whether a :func:`flat_set` row is right: every pick and place within ``mm`` and ``deg``,
    and the plan the moves that remain."""
    return r["worst_mm"] <= mm and r["worst_deg"] <= deg and r["plan"] == r["remaining"]


def flat_main(args) -> int:
    """The flat-cards benchmark (``--flat``): a table row per set, then the count of right ones."""
    print("| set | lens | worst mm | worst deg | thickness learned (mm) | in place | plan | moves left |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    lenses = list(LENSES)
    for seed in range(args.first, args.first + args.sets):
        r = flat_set(args.out / f"flat{seed:02d}", seed, lenses[seed % len(lenses)], args.cards, args.style,
                     not args.points, args.card_mm)
        rows.append(r)
        thick = ", ".join(f"{'flat' if t <= 5.0 else f'{t:.0f}'}+-{sd:.0f} {how}" for t, sd, how in
                          zip(r["thickness_mm"], r["thickness_sd_mm"], r["thickness_from"]))
        print(f"| {seed} | {r['lens']} | {r['worst_mm']:.2f} | {r['worst_deg']:.2f} | {thick} | {r['placed']} | "
              f"{r['plan'] if r['plan'] is not None else r['why']} | {r['remaining']} |", flush=True)
    good = sum(flat_ok(r) for r in rows)
    print(f"{good} of {len(rows)} sets: every pick and place within 2 mm and 1 deg, the plan from a new photograph "
          "the moves left")
    return 0 if good == len(rows) else 1


def main(argv: list[str] | None = None) -> int:
    """``python tests/photos.py [--sets N] [--out DIR]``: generate N sets (every other one through
    a distorting lens), and print per set the worst learned pose error, the types, and the plan
    from a new photograph against the moves that remain. With ``--flat``, the flat-cards
    benchmark instead (:func:`flat_set`: printed cards put down anywhere, no lens, a barrel
    lens and a pincushion lens in turn, the camera's intrinsics known, no depth, calibrated
    from the printed marker sheet alone; the plan through the ``vsl pddl`` and ``vsl plan``
    command lines)."""
    import argparse
    import tempfile

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--sets", type=int, default=20)
    p.add_argument("--first", type=int, default=0, help="the first set's seed (--flat)")
    p.add_argument("--cards", type=int, default=4)
    p.add_argument("--flat", action="store_true", help="the flat-cards benchmark")
    p.add_argument("--style", choices=sorted(STYLES), default="printed", help="the cards' print (--flat)")
    p.add_argument("--points", action="store_true",
                   help="calibrate from given points instead of the printed marker sheet (--flat)")
    p.add_argument("--card-mm", type=float, default=1.5,
                   help="how thick the cards are, in mm (--flat, with the marker sheet; paper is 0.3)")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    args.out = args.out or Path(tempfile.mkdtemp(prefix="vsl-photos-"))
    if args.flat:
        return flat_main(args)
    out = args.out
    rows = []
    print("| set | lens | worst mm | worst deg | objects | types | in place | plan | moves left |")
    print("|---|---|---|---|---|---|---|---|---|")
    for seed in range(args.sets):
        r = score_set(out / f"set{seed:02d}", seed, args.cards, BARREL if seed % 2 else None)
        rows.append(r)
        print(f"| {seed} | {'barrel' if r['lens'] else 'none'} | {r['worst_mm']:.2f} | {r['worst_deg']:.2f} | "
              f"{r['objects']} | {r['types']} | {r['placed']} | {r['plan']} | {r['remaining']} |", flush=True)
    good = sum(r["worst_mm"] <= 5 and r["worst_deg"] <= 3 and r["types"] == r["objects"] == args.cards
               and r["plan"] == r["remaining"] for r in rows)
    print(f"{good} of {len(rows)} sets: poses within 5 mm and 3 deg, every card its own type, the plan the moves left")
    return 0 if good == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
