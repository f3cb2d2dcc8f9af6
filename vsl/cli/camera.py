"""The verbs of a real camera: ``vsl markers`` (a sheet of markers, or a ChArUco board, to
print) and ``vsl calibrate`` (a camera's intrinsics and lens distortion from board photos)."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from vsl.cli import checks as check
from vsl.cli import gate as paths
from vsl.errors import VslError

log = logging.getLogger("vsl.cli")


def _mm(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of millimetres, got {text!r}") from None
    if not 0 < value < 1000:
        raise argparse.ArgumentTypeError(f"expected millimetres above 0 and below 1000, got {text}")
    return value


def _dpi(text: str) -> float:
    from vsl.camera.sheet import MAX_DPI, MIN_DPI

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected dots per inch, got {text!r}") from None
    if not MIN_DPI <= value <= MAX_DPI:
        raise argparse.ArgumentTypeError(f"dpi must be from {MIN_DPI} to {MAX_DPI}, got {text}")
    return value


def _squares(text: str) -> tuple[int, int]:
    try:
        cols, rows = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected COLUMNSxROWS such as 7x5, got {text!r}") from None
    if not (3 <= cols <= 40 and 3 <= rows <= 40):
        raise argparse.ArgumentTypeError(f"a board of {cols}x{rows} squares is out of range (3..40 each)")
    return cols, rows


def _spec(args: argparse.Namespace):
    from vsl.camera.board import CharucoSpec

    return CharucoSpec(args.squares, args.square_mm if args.square_mm is not None else 30.0,
                       args.marker_mm if args.marker_mm is not None else 22.0, args.dictionary)


def _write_pictures(out: Path, stem: str, image, size_mm: tuple[float, float], dpi: float) -> str:
    """``stem.png`` and ``stem.pdf`` in ``out``; what was written, or why the PDF was not."""
    from vsl.camera.sheet import pdf_bytes, png_bytes
    from vsl.io import atomic_write_bytes

    atomic_write_bytes(out / f"{stem}.png", png_bytes(image, dpi))
    try:
        atomic_write_bytes(out / f"{stem}.pdf", pdf_bytes(image, size_mm, dpi))
    except VslError as e:
        log.warning("%s", e)
        return f"{out / stem}.png ({image.shape[1]} x {image.shape[0]} px at {dpi:g} dpi; no PDF)"
    return (f"{out / stem}.png ({image.shape[1]} x {image.shape[0]} px at {dpi:g} dpi), {out / stem}.pdf "
            f"({size_mm[0]:g} x {size_mm[1]:g} mm)")


def cmd_markers(args: argparse.Namespace) -> int:
    from vsl.camera.sheet import PAPERS, SheetDesign, draw_sheet, sheet_json
    from vsl.io import atomic_write_json

    if args.board is None and (args.squares is not None or args.square_mm is not None):
        raise VslError("--squares and --square-mm describe a ChArUco board: give --board charuco too")
    stem = "charuco" if args.board else "markers"
    args.out.mkdir(parents=True, exist_ok=True)
    if args.board:
        from vsl.camera.board import board_json, draw_board

        args.squares = args.squares or (7, 5)
        spec = _spec(args)
        image = draw_board(spec, args.paper, args.dpi)
        wrote = _write_pictures(args.out, stem, image, PAPERS[args.paper], args.dpi)
        atomic_write_json(args.out / f"{stem}.json", board_json(spec, args.paper, args.dpi))
        print(f"wrote {wrote} and {args.out / stem}.json: {spec.describe()}, on {args.paper} paper")
        print("print it at actual size, lay it flat, photograph it from 10 or more sides with the camera and lens "
              f"of the demonstrations, and run: vsl calibrate PHOTOS... {spec.options()}")
        return 0
    design = SheetDesign(args.paper, args.marker_mm if args.marker_mm is not None else 40.0, args.dictionary)
    image = draw_sheet(design, args.dpi)
    wrote = _write_pictures(args.out, stem, image, design.size_mm, args.dpi)
    atomic_write_json(args.out / f"{stem}.json", sheet_json(design, args.dpi))
    print(f"wrote {wrote} and {args.out / stem}.json: {len(design.centres_mm())} markers of {design.marker_mm:g} mm "
          f"from {design.dictionary}, on {args.paper} paper")
    print("print it at actual size (no fit to page) and check that its bar measures 100 mm; tape it down flat where "
          "the camera sees it, and name markers.json in demo.json's calibration (\"markers\": \"markers.json\")")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from vsl.camera.board import MAX_RMS_PX, calibrate_lens
    from vsl.io import read_rgb

    spec = _spec(args)
    photos = [(str(p), read_rgb(p)) for p in args.photos]
    result = calibrate_lens(photos, spec, fit_k3=args.k3)
    for name, why in result.skipped:
        log.warning("%s: not used: %s", name, why)
    k, s = result.intrinsics, result.std
    print(f"{spec.describe()}: found in {len(result.used)} of {len(photos)} photos, {result.corners} corners")
    print(f"fx {k.fx:.2f}  fy {k.fy:.2f}  cx {k.cx:.2f}  cy {k.cy:.2f} px  (standard deviations "
          f"{s['fx']:.2f} {s['fy']:.2f} {s['cx']:.2f} {s['cy']:.2f})")
    names = ("k1", "k2", "p1", "p2", "k3")[:len(result.distortion)]
    print("distortion " + "  ".join(f"{n} {c:.5f}" for n, c in zip(names, result.distortion)) +
          "  (standard deviations " + " ".join(f"{s[n]:.5f}" for n in names) + ")")
    print(f"RMS reprojection error {result.rms:.3f} px (refused above {MAX_RMS_PX:g} px)")
    if args.out is None:
        import json

        print(json.dumps(result.to_dict()))
        return 0
    check.write_json(args.out, result.to_dict(), args.stdout)
    print(f"wrote {args.out}: the intrinsics of demo.json's calibration (\"intrinsics\": {{...}}), distortion "
          "included")
    return 0


def register(sub) -> None:
    """Add this module's verbs to the parser's subcommands."""
    from vsl.camera.sheet import PAPERS

    p = check.verb(sub, "markers", "write a sheet of markers (or a ChArUco board) to print at true scale")
    p.add_argument("--out", type=paths.sheet_out, required=True, help="folder for the PNG, the PDF and the layout JSON")
    p.add_argument("--paper", choices=sorted(PAPERS), default="a4", help="paper, landscape (default a4)")
    p.add_argument("--dpi", type=_dpi, default=300.0, help="resolution of the PNG (default 300)")
    p.add_argument("--marker-mm", type=_mm, help="side of each marker's black square (default 40; on a board 22)")
    p.add_argument("--dictionary", default="DICT_4X4_50", help="ArUco dictionary (default DICT_4X4_50)")
    p.add_argument("--board", choices=["charuco"], help="a ChArUco board for vsl calibrate instead of a sheet")
    p.add_argument("--squares", type=_squares, help="the board's squares, COLUMNSxROWS (default 7x5)")
    p.add_argument("--square-mm", type=_mm, help="the board's square side (default 30)")
    p.set_defaults(func=cmd_markers)
    p = check.verb(sub, "calibrate", "measure a camera's intrinsics and lens distortion from ChArUco board photos")
    p.add_argument("photos", type=paths.image, nargs="+", help="photos of the board (10 or more, from different sides)")
    p.add_argument("--board", choices=["charuco"], default="charuco", help="the board photographed (charuco)")
    p.add_argument("--squares", type=_squares, default=(7, 5), help="its squares, COLUMNSxROWS (default 7x5)")
    p.add_argument("--square-mm", type=_mm, default=30.0, help="its square side as printed (default 30)")
    p.add_argument("--marker-mm", type=_mm, default=22.0, help="its markers' side as printed (default 22)")
    p.add_argument("--dictionary", default="DICT_4X4_50", help="its ArUco dictionary (default DICT_4X4_50)")
    p.add_argument("--k3", action="store_true", help="also fit k3 (a wide-angle lens); default k1, k2, p1, p2")
    p.add_argument("--out", type=paths.json_out, metavar="FILE", help="write the intrinsics block here (default: "
                   "print it)")
    p.set_defaults(func=cmd_calibrate)
