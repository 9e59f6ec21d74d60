"""Synthetic shapes with labelled corners, for MagicPoint-style detector pre-training.

Our own generator after the idea of SuperPoint's "Synthetic Shapes" (DeTone et al., 2018):
simple geometric primitives whose interest points are unambiguous by construction: line
end points and junctions, polygon vertices, checkerboard inner corners, star centres and tips.
Ellipses and blurred blobs are distractors without corners, so the detector learns that
edges and smooth curves are not keypoints.

Shapes are drawn one after the other on a textured background; a corner of an earlier shape that a
later shape covers is dropped (it no longer exists in the image). Every draw is anti-aliased and
the final image gets blur and noise, so corner labels are accurate to about one pixel.
"""

from dataclasses import dataclass
from typing import List, Tuple

import cv2
import numpy as np


@dataclass
class ShapesConfig:
    height: int = 120
    width: int = 160
    min_shapes: int = 2  # shapes per image (besides the background)
    max_shapes: int = 6
    min_contrast: int = 40  # minimum grey-level difference between a shape and its surroundings


def _background(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Smooth random background: a low-frequency field plus a few blurred blobs (no corners)."""
    base = rng.uniform(0, 255)
    small = rng.uniform(-60, 60, size=(max(2, h // 30), max(2, w // 30))).astype(np.float32)
    field = cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)
    img = np.clip(base + field, 0, 255)
    for _ in range(rng.integers(0, 4)):
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(w // 10, w // 3)), int(rng.integers(h // 10, h // 3)))
        cv2.ellipse(img, centre, axes, float(rng.uniform(0, 180)), 0, 360, float(rng.uniform(0, 255)), -1)
    return cv2.GaussianBlur(img, (0, 0), sigmaX=float(rng.uniform(3, 8)))


def _contrasting_colour(rng: np.random.Generator, img: np.ndarray, mask: np.ndarray, min_contrast: int) -> float:
    """A grey level that differs from the mean under `mask` by at least min_contrast."""
    under = float(img[mask > 0].mean()) if mask.any() else 127.0
    for _ in range(20):
        c = float(rng.uniform(0, 255))
        if abs(c - under) >= min_contrast:
            return c
    return 255.0 if under < 128 else 0.0


class _Canvas:
    """Image plus the list of currently visible corners (x, y) in pixels."""

    def __init__(self, img: np.ndarray):
        self.img = img
        self.corners: List[Tuple[float, float]] = []

    def paint(self, mask: np.ndarray, colour: float, new_corners: np.ndarray) -> None:
        h, w = self.img.shape
        # Earlier corners that the new shape covers are gone, except where the new shape's own
        # corner coincides (a shared vertex is still a corner).
        kept = []
        for x, y in self.corners:
            xi, yi = int(round(x)), int(round(y))
            if 0 <= xi < w and 0 <= yi < h and mask[yi, xi] > 0:
                continue
            kept.append((x, y))
        self.corners = kept
        alpha = mask.astype(np.float32) / 255.0
        self.img = self.img * (1 - alpha) + colour * alpha
        for x, y in new_corners:
            if 0 <= x <= w - 1 and 0 <= y <= h - 1:
                self.corners.append((float(x), float(y)))


def _aa_mask(h: int, w: int, draw) -> np.ndarray:
    """Anti-aliased mask: drawn at 4x with integer coordinates, then area-downsampled."""
    s = 4
    big = np.zeros((h * s, w * s), np.uint8)
    draw(big, s)
    return cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA)


def _pts(p: np.ndarray, s: int) -> np.ndarray:
    # Pixel centres are at integer coordinates; at scale s the centre of pixel x is s*x + (s-1)/2.
    return np.round(p * s + (s - 1) / 2).astype(np.int32)


def _draw_polygon(rng, canvas: _Canvas, cfg: ShapesConfig) -> None:
    h, w = cfg.height, cfg.width
    n = int(rng.integers(3, 7))
    centre = rng.uniform([0.1 * w, 0.1 * h], [0.9 * w, 0.9 * h])
    radius = rng.uniform(0.08, 0.3) * min(h, w) * 1.5
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radii = radius * rng.uniform(0.5, 1.0, n)
    verts = centre + np.stack([np.cos(angles), np.sin(angles)], 1) * radii[:, None]
    # Reject nearly flat vertices (interior angle close to 180 degrees): they are not corners.
    keep = []
    for i in range(n):
        a, b, c = verts[i - 1], verts[i], verts[(i + 1) % n]
        u, v = a - b, c - b
        cosang = np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v) + 1e-9)
        if cosang > -0.94:
            keep.append(i)
    verts = verts[keep]
    if len(verts) < 3:
        return
    mask = _aa_mask(h, w, lambda big, s: cv2.fillPoly(big, [_pts(verts, s)], 255, cv2.LINE_8))
    canvas.paint(mask, _contrasting_colour(rng, canvas.img, mask, cfg.min_contrast), verts)


def _draw_lines(rng, canvas: _Canvas, cfg: ShapesConfig) -> None:
    h, w = cfg.height, cfg.width
    for _ in range(int(rng.integers(1, 4))):
        p0 = rng.uniform([0, 0], [w - 1, h - 1])
        length = rng.uniform(0.15, 0.6) * min(h, w) * 1.5
        ang = rng.uniform(0, 2 * np.pi)
        p1 = p0 + length * np.array([np.cos(ang), np.sin(ang)])
        thickness = int(rng.integers(1, 4))
        ends = np.stack([p0, p1])
        mask = _aa_mask(h, w, lambda big, s: cv2.line(big, tuple(_pts(p0, s)), tuple(_pts(p1, s)), 255,
                                                      thickness * s, cv2.LINE_8))
        canvas.paint(mask, _contrasting_colour(rng, canvas.img, mask, cfg.min_contrast), ends)


def _draw_star(rng, canvas: _Canvas, cfg: ShapesConfig) -> None:
    h, w = cfg.height, cfg.width
    centre = rng.uniform([0.15 * w, 0.15 * h], [0.85 * w, 0.85 * h])
    n = int(rng.integers(3, 6))
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    # Tips well apart, so that each branch is its own line.
    if n > 1 and np.min(np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))) < 0.5:
        return
    radii = rng.uniform(0.15, 0.4, n) * min(h, w)
    tips = centre + np.stack([np.cos(angles), np.sin(angles)], 1) * radii[:, None]
    thickness = int(rng.integers(1, 3))

    def draw(big, s):
        for t in tips:
            cv2.line(big, tuple(_pts(centre, s)), tuple(_pts(t, s)), 255, thickness * s, cv2.LINE_8)

    mask = _aa_mask(h, w, draw)
    canvas.paint(mask, _contrasting_colour(rng, canvas.img, mask, cfg.min_contrast), np.vstack([centre, tips]))


def _draw_checkerboard(rng, canvas: _Canvas, cfg: ShapesConfig) -> None:
    """A perspective-warped checkerboard; its labelled corners are the inner grid corners and the
    board's four outer corners (edge crossings in between are T-junctions of two colours only when
    the background differs, so they are labelled too)."""
    h, w = cfg.height, cfg.width
    rows, cols = int(rng.integers(2, 6)), int(rng.integers(2, 6))
    size = rng.uniform(0.4, 0.9) * min(h, w)
    cell = size / max(rows, cols)
    grid = np.stack(np.meshgrid(np.arange(cols + 1), np.arange(rows + 1)), -1).reshape(-1, 2) * cell
    src = np.float32([[0, 0], [cols * cell, 0], [cols * cell, rows * cell], [0, rows * cell]])
    offset = rng.uniform([0.05 * w, 0.05 * h], [0.95 * w - cols * cell * 0.6, 0.95 * h - rows * cell * 0.6])
    jitter = rng.uniform(-0.2, 0.2, (4, 2)) * cell * 2
    dst = np.float32(src + offset + jitter)
    H = cv2.getPerspectiveTransform(src, dst)
    pts = cv2.perspectiveTransform(grid.reshape(-1, 1, 2).astype(np.float64), H).reshape(rows + 1, cols + 1, 2)
    c0 = _contrasting_colour(rng, canvas.img, np.ones((h, w), np.uint8), cfg.min_contrast)
    c1 = float(np.clip(255 - c0 + rng.uniform(-30, 30), 0, 255))
    if abs(c1 - c0) < cfg.min_contrast:
        c1 = 255.0 if c0 < 128 else 0.0
    quads = [(r, c, np.stack([pts[r, c], pts[r, c + 1], pts[r + 1, c + 1], pts[r + 1, c]]))
             for r in range(rows) for c in range(cols)]
    masks = []
    for parity in (0, 1):  # one anti-aliased mask per colour: two draws instead of one per cell
        masks.append(_aa_mask(h, w, lambda big, s: cv2.fillPoly(
            big, [_pts(q, s) for r, c, q in quads if (r + c) % 2 == parity], 255, cv2.LINE_8)))
    for m, colour in zip(masks, (c0, c1)):
        canvas.img = canvas.img * (1 - m / 255.0) + colour * (m / 255.0)
    whole = np.maximum(masks[0], masks[1])
    # Covered corners go; the board's own corners are every grid point.
    covered = whole.astype(np.uint8)
    canvas.corners = [(x, y) for x, y in canvas.corners
                      if not (0 <= int(round(y)) < h and 0 <= int(round(x)) < w and covered[int(round(y)), int(round(x))] > 0)]
    for x, y in pts.reshape(-1, 2):
        if 0 <= x <= w - 1 and 0 <= y <= h - 1:
            canvas.corners.append((float(x), float(y)))


def _draw_ellipse(rng, canvas: _Canvas, cfg: ShapesConfig) -> None:
    h, w = cfg.height, cfg.width
    centre = rng.uniform([0, 0], [w, h])
    axes = rng.uniform(0.05, 0.25, 2) * min(h, w) * 1.5
    angle = float(rng.uniform(0, 180))
    mask = _aa_mask(h, w, lambda big, s: cv2.ellipse(big, tuple(_pts(centre, s)), tuple(int(a * s) for a in axes),
                                                     angle, 0, 360, 255, -1, cv2.LINE_8))
    canvas.paint(mask, _contrasting_colour(rng, canvas.img, mask, cfg.min_contrast), np.zeros((0, 2)))


_DRAWERS = (_draw_polygon, _draw_lines, _draw_star, _draw_checkerboard, _draw_ellipse)
_WEIGHTS = np.array([0.3, 0.2, 0.15, 0.15, 0.2])


def generate(rng: np.random.Generator, cfg: ShapesConfig = ShapesConfig()) -> Tuple[np.ndarray, np.ndarray]:
    """One image (uint8 [H,W]) and its visible corners (float32 [N,2], x, y pixels)."""
    canvas = _Canvas(_background(rng, cfg.height, cfg.width))
    for _ in range(int(rng.integers(cfg.min_shapes, cfg.max_shapes + 1))):
        drawer = _DRAWERS[rng.choice(len(_DRAWERS), p=_WEIGHTS)]
        drawer(rng, canvas, cfg)
    img = canvas.img
    # Final blur and noise so that edges are never perfectly sharp (as in camera images).
    img = cv2.GaussianBlur(img.astype(np.float32), (0, 0), sigmaX=float(rng.uniform(0.3, 1.0)))
    img = img + rng.normal(0, rng.uniform(0, 8), img.shape)
    img = np.clip(img, 0, 255).astype(np.uint8)
    corners = np.array(canvas.corners, np.float32).reshape(-1, 2)
    # Merge corners closer than 2 px (e.g. a star tip on a polygon vertex): one keypoint.
    if len(corners) > 1:
        keep = np.ones(len(corners), bool)
        for i in range(len(corners)):
            if keep[i]:
                d = np.linalg.norm(corners[i + 1:] - corners[i], axis=1)
                keep[i + 1:] &= d >= 2.0
        corners = corners[keep]
    return img, corners
