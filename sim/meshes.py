"""Textured meshes written at run time: extruded polygons whose top face carries a look.

Each body gets an OBJ file and a texture atlas PNG in a scratch folder owned by the
scene. The atlas holds the top-face image in its upper part and a strip of the side
colour below it; side faces map into that strip.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sim.textures import Look, render_look

SIDE_STRIP = 8  # atlas rows of side colour under the top-face image


def _area2(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def triangulate(poly: np.ndarray) -> list[tuple[int, int, int]]:
    """Ear-clipping triangulation of a simple counter-clockwise polygon (each ear's test against
    the remaining corners at once: 256 corners in a few hundredths of a second)."""
    pts = np.asarray(poly, float)
    idx = list(range(len(pts)))
    tris: list[tuple[int, int, int]] = []

    def cross(o, u, v):
        return (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (v[..., 0] - o[..., 0])

    guard = 0
    while len(idx) > 3 and guard < 10000:
        guard += 1
        rest = pts[idx]
        for k in range(len(idx)):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = pts[i0], pts[i1], pts[i2]
            if cross(a, b, c) <= 1e-12:
                continue  # reflex or degenerate corner
            others = np.ones(len(idx), bool)
            others[[k - 1, k, (k + 1) % len(idx)]] = False
            q = rest[others]
            if np.any((cross(a, b, q) >= 0) & (cross(b, c, q) >= 0) & (cross(c, a, q) >= 0)):
                continue
            tris.append((i0, i1, i2))
            idx.pop(k)
            break
        else:
            break
    if len(idx) == 3:
        tris.append((idx[0], idx[1], idx[2]))
    return tris


@dataclass(frozen=True)
class MeshFiles:
    obj: Path
    texture: Path


def write_prism(folder: Path, name: str, polygon: np.ndarray, height: float, look: Look,
                texels_per_metre: float = 2500.0, top_image: np.ndarray | None = None) -> MeshFiles:
    """Write an extruded polygon (body frame, z from -height/2 to +height/2) with ``look`` on top.

    ``top_image`` (RGB) replaces the drawn look on the top face, e.g. a fiducial marker.
    """
    poly = np.asarray(polygon, float)
    if _area2(poly) < 0:
        poly = poly[::-1]
    lo, hi = poly.min(0), poly.max(0)
    span = hi - lo
    tw = int(np.clip(span[0] * texels_per_metre, 64, 512))
    th = int(np.clip(span[1] * texels_per_metre, 64, 512))
    if top_image is not None:
        th, tw = top_image.shape[:2]
        top = top_image
    else:
        top = render_look(look, tw, th)
    atlas = np.empty((th + SIDE_STRIP, tw, 3), np.uint8)
    atlas[:th] = top
    atlas[th:] = look.edge_color
    tex_path = folder / f"{name}.png"
    cv2.imwrite(str(tex_path), cv2.cvtColor(atlas, cv2.COLOR_RGB2BGR))

    rows = th + SIDE_STRIP
    lines = [f"# {name}", f"mtllib {name}.mtl"]
    n = len(poly)
    hz = height / 2.0
    for x, y in poly:
        lines.append(f"v {x:.6f} {y:.6f} {hz:.6f}")
    for x, y in poly:
        lines.append(f"v {x:.6f} {y:.6f} {-hz:.6f}")
    # top-face uv: image row 0 is the +y edge, column 0 the -x edge
    for x, y in poly:
        u = (x - lo[0]) / span[0]
        row = (hi[1] - y) / span[1] * th
        lines.append(f"vt {u:.6f} {1.0 - row / rows:.6f}")
    side_v = 1.0 - (th + SIDE_STRIP / 2) / rows
    lines.append(f"vt 0.5 {side_v:.6f}")
    side_vt = n + 1
    lines.append("vn 0 0 1")
    lines.append("vn 0 0 -1")
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        d = b - a
        nrm = np.array([d[1], -d[0]]) / (np.linalg.norm(d) + 1e-12)
        lines.append(f"vn {nrm[0]:.6f} {nrm[1]:.6f} 0")
    lines.append(f"usemtl {name}")
    triangles = triangulate(poly)
    for a, b, c in triangles:
        lines.append(f"f {a + 1}/{a + 1}/1 {b + 1}/{b + 1}/1 {c + 1}/{c + 1}/1")
    for a, b, c in triangles:
        lines.append(f"f {n + c + 1}/{side_vt}/2 {n + b + 1}/{side_vt}/2 {n + a + 1}/{side_vt}/2")
    for i in range(n):
        j = (i + 1) % n
        k = 3 + i
        t0, t1, b0, b1 = i + 1, j + 1, n + i + 1, n + j + 1
        lines.append(f"f {b0}/{side_vt}/{k} {b1}/{side_vt}/{k} {t1}/{side_vt}/{k}")
        lines.append(f"f {b0}/{side_vt}/{k} {t1}/{side_vt}/{k} {t0}/{side_vt}/{k}")
    obj_path = folder / f"{name}.obj"
    obj_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    (folder / f"{name}.mtl").write_text(
        f"newmtl {name}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {name}.png\n", encoding="utf-8")
    return MeshFiles(obj_path, tex_path)


def rectangle(length: float, width: float) -> np.ndarray:
    """Counter-clockwise rectangle centred at the origin, ``length`` along x."""
    a, b = length / 2.0, width / 2.0
    return np.array([[-a, -b], [a, -b], [a, b], [-a, b]])
