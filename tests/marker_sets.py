"""Sets of :mod:`marker_photos` scored end to end: ``python tests/marker_sets.py --sets 20``
generates demonstrations calibrated from the marker sheet alone, learns each, and plans from a
new photograph of it, printing a row per set."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from marker_photos import moved, sheet_card_demonstration


def score_sheet_set(folder: Path, seed: int, n_cards: int = 4, distortion: np.ndarray | None = None,
                    handheld: bool = False, planner: str = "fast-downward") -> dict:
    """Generate one set, learn it, and plan from a new photograph (by the same camera, or, held in
    a hand, from a little elsewhere) with some cards already in place; as :func:`photos.score_set`."""
    from photos import pose_errors

    import vsl
    from symbolic.api import pddl_for_image
    from symbolic.learn import build_model
    from symbolic.planning import plan
    from vsl.camera.lens import read_world
    from vsl.errors import VslError

    card_set = sheet_card_demonstration(folder, seed, n_cards, distortion=distortion, handheld=handheld)
    learned = vsl.learn_folder(folder)
    mm, deg = pose_errors(card_set, learned)
    model = build_model(learned)
    objects = [i for i in model.instances if i.kind == "object"]
    rng = np.random.default_rng([seed, 98])
    placed = int(rng.integers(0, n_cards))
    photo, _ = card_set.world_photo(placed, rng, moved(card_set.camera, rng) if handheld else None)
    cv2.imwrite(str(Path(folder) / "world.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    rgb, _ = read_world(folder, Path(folder) / "world.png")  # as vsl pddl DEMO --world world.png does
    row = {"seed": seed, "cards": n_cards, "lens": distortion is not None, "worst_mm": mm, "worst_deg": deg,
           "thickness_mm": [round(1000 * op.thickness, 1) for op in learned.operations],
           "types": len({i.type for i in objects}), "objects": len(objects), "placed": placed,
           "remaining": n_cards - placed}
    try:
        texts = pddl_for_image(model, rgb, name="world.png")
    except VslError as e:
        return {**row, "plan": None, "solved": f"vsl pddl: {e}"}
    texts.write(Path(folder) / "pddl")
    result = plan((Path(folder) / "pddl" / "domain.pddl", Path(folder) / "pddl" / "problem.pddl"), planner, 60.0)
    return {**row, "plan": result.length, "solved": result.status.name}


def main(argv: list[str] | None = None) -> int:
    """``python tests/marker_sets.py [--sets N] [--lens every|alternate] [--out DIR]``: N sets
    calibrated from the marker sheet alone (through a barrel lens, every one or every other one;
    every third held in a hand): the worst learned pose error, the thickness learned, and the plan
    from a new photograph."""
    import argparse
    import tempfile

    from photos import BARREL

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--sets", type=int, default=20)
    p.add_argument("--cards", type=int, default=4)
    p.add_argument("--lens", choices=["every", "alternate"], default="alternate")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="vsl-marker-photos-"))
    rows = []
    print("| set | lens | camera | worst mm | worst deg | thickness (mm) | objects | types | in place | plan | moves left |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for seed in range(args.sets):
        lens = BARREL if args.lens == "every" or seed % 2 else None
        r = score_sheet_set(out / f"set{seed:02d}", seed, args.cards, lens, handheld=seed % 3 == 2)
        rows.append(r)
        print(f"| {seed} | {'barrel' if r['lens'] else 'none'} | {'hand' if seed % 3 == 2 else 'fixed'} | "
              f"{r['worst_mm']:.2f} | {r['worst_deg']:.2f} | {', '.join(map(str, r['thickness_mm']))} | "
              f"{r['objects']} | {r['types']} | {r['placed']} | {r['plan'] if r['plan'] is not None else r['solved']} | "
              f"{r['remaining']} |", flush=True)
    good = sum(r["worst_mm"] <= 2 and r["worst_deg"] <= 1 and r["types"] == r["objects"] == args.cards
               and r["plan"] == r["remaining"] for r in rows)
    print(f"{good} of {len(rows)} sets: poses within 2 mm and 1 deg, every card its own type, the plan the moves left")
    return 0 if good == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
