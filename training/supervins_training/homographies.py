"""Random homographies for training pairs, homographic adaptation and the evaluation.

A homography is drawn by moving the four corners of the image (SuperPoint's recipe): a random
scale about the centre, an in-plane rotation, a translation and independent perspective
displacements of the corners, each bounded so that the warped image still covers most of the
view. Two presets: `VIO_MOTION` is the small inter-frame motion of a camera at 20 Hz (the
matcher must be best at this), `WIDE` the larger view changes of loop closure and of the
evaluation.
"""

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass
class HomographyRange:
    max_rotation_deg: float = 25.0
    scale_range: tuple = (0.75, 1.3)
    max_translation: float = 0.15  # fraction of the image size
    max_perspective: float = 0.15  # corner displacement, fraction of the image size


VIO_MOTION = HomographyRange(max_rotation_deg=8.0, scale_range=(0.9, 1.12), max_translation=0.12, max_perspective=0.06)
WIDE = HomographyRange(max_rotation_deg=30.0, scale_range=(0.7, 1.4), max_translation=0.15, max_perspective=0.2)


def sample_homography(rng: np.random.Generator, width: int, height: int, r: HomographyRange) -> np.ndarray:
    """H (3x3, float64) mapping pixel coordinates of the source image to the warped image."""
    w, h = float(width), float(height)
    src = np.array([[0, 0], [w, 0], [w, h], [0, h]], np.float64)
    for _ in range(50):
        centre = np.array([w / 2, h / 2])
        scale = np.exp(rng.uniform(np.log(r.scale_range[0]), np.log(r.scale_range[1])))
        ang = np.radians(rng.uniform(-r.max_rotation_deg, r.max_rotation_deg))
        rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        dst = (src - centre) @ rot.T * scale + centre
        dst += rng.uniform(-r.max_translation, r.max_translation, 2) * [w, h]
        dst += rng.uniform(-r.max_perspective, r.max_perspective, (4, 2)) * [w, h] / 2
        H = cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32)).astype(np.float64)
        # The warped image must still show a good part of the source: the centre of the target
        # view must map inside the source, and the quad must stay convex (no fold).
        inv = np.linalg.inv(H)
        c = warp_points(np.array([[w / 2, h / 2]]), inv)[0]
        cross = [np.cross(dst[(i + 1) % 4] - dst[i], dst[(i + 2) % 4] - dst[(i + 1) % 4]) for i in range(4)]
        if 0.2 * w < c[0] < 0.8 * w and 0.2 * h < c[1] < 0.8 * h and (all(x > 0 for x in cross)):
            return H
    return np.eye(3)


def warp_points(points: np.ndarray, H: np.ndarray) -> np.ndarray:
    """points [N,2] (x, y) -> H applied, [N,2]."""
    p = np.concatenate([points, np.ones((len(points), 1))], 1) @ H.T
    return p[:, :2] / p[:, 2:3]


def warp_image(image: np.ndarray, H: np.ndarray, width: int, height: int, border_value: float = 0.0) -> np.ndarray:
    return cv2.warpPerspective(image, H, (width, height), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=border_value)


def valid_mask(H: np.ndarray, src_width: int, src_height: int, width: int, height: int, erode: int = 2) -> np.ndarray:
    """uint8 mask of the target pixels that see the source image (eroded by `erode` px)."""
    m = cv2.warpPerspective(np.ones((src_height, src_width), np.uint8), H, (width, height), flags=cv2.INTER_NEAREST)
    if erode > 0:
        m = cv2.erode(m, np.ones((2 * erode + 1, 2 * erode + 1), np.uint8))
    return m
