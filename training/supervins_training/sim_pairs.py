"""Simulator frame pairs with ground-truth correspondences from the rendered depth and poses.

`supervins sim ... --depth` writes, next to each camera's images (EuRoC layout):

    mav0/cam{c}/data.csv, data/<t>.png          the images (distorted, radial-tangential)
    mav0/cam{c}/sensor.yaml                      intrinsics [fu, fv, cu, cv], distortion, resolution
    mav0/cam{c}/depth/data.csv, data/<t>.png     16-bit depth along the optical axis in mm (0: no
                                                 surface) and the pose T_world_camera of each image

Pixel centres are at integer coordinates, as for the camera model and SuperPoint's keypoints.
A keypoint of view A is unprojected with the depth at its nearest pixel, moved into view B by the
two poses and projected through B's distortion; it is unmatchable when that leaves B or lands
behind a nearer surface of B's depth (occluded), and ignored when its own depth is unknown (no
surface, or a depth edge within its 3x3 neighbourhood, where the nearest pixel may belong to
either side). Both directions, then features.labels_from_projections (mutual nearest, the same
match_px / unmatched_px as the homography pairs).

Pairs follow the motion statistics of VIO (PairSampler): mostly gaps of 1-3 frames at 20 Hz
(the front end's frame-to-frame matching), some gaps of up to 2 s (re-detection after a
tracking loss, loop-like views), only pairs that overlap enough.

Every malformed or missing file raises SimDataError naming the file (and line).
"""

import csv
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import cv2
import numpy as np
import torch
import yaml

from . import features

# Depth agreement (occlusion test): the depth of B at the projection must be within
# DEPTH_REL_TOL * z + DEPTH_ABS_TOL_M of the projected point's depth z. Why these values: the pose
# and depth are exact renders, so the only disagreement of a visible point comes from sampling
# (nearest pixel, up to 0.7 px off the projection: on the floor seen at a grazing angle the depth
# changes by ~0.7 % of z per pixel at 5 m, more closer to the horizon) and the 1 mm quantisation.
# 2 % covers surfaces up to ~3 px of depth change per 2 % and 2 cm covers near surfaces and the
# quantisation, while an occluder (the boxes stand >= 0.5 m from the path, their faces are
# >= 10 cm in front of what they hide) is far outside it.
DEPTH_REL_TOL = 0.02
DEPTH_ABS_TOL_M = 0.02

VISIBLE, OUTSIDE, OCCLUDED, UNKNOWN = 0, 1, 2, 3


class SimDataError(Exception):
    """A simulator sequence file is missing or malformed; the message names it."""


def depth_tolerance(z: np.ndarray) -> np.ndarray:
    return DEPTH_REL_TOL * z + DEPTH_ABS_TOL_M


@dataclass
class Calibration:
    """Pinhole + radial-tangential (k1, k2, p1, p2) camera, EuRoC sensor.yaml."""

    K: np.ndarray  # 3x3
    dist: np.ndarray  # k1, k2, p1, p2
    width: int
    height: int

    def unproject(self, pix: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Distorted pixels [N,2] with depths along the optical axis [N] -> camera points [N,3]."""
        if len(pix) == 0:
            return np.zeros((0, 3))
        xy = cv2.undistortPointsIter(pix.reshape(-1, 1, 2).astype(np.float64), self.K, self.dist, None, None,
                                     (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)).reshape(-1, 2)
        return np.concatenate([xy * z[:, None], z[:, None]], 1)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Camera points [N,3] (z > 0) -> distorted pixels [N,2]."""
        if len(points) == 0:
            return np.zeros((0, 2))
        pix, _ = cv2.projectPoints(points.reshape(-1, 1, 3).astype(np.float64), np.zeros(3), np.zeros(3), self.K,
                                   self.dist)
        return pix.reshape(-1, 2)


def _read_yaml(path: str) -> Dict:
    if not os.path.isfile(path):
        raise SimDataError(f"{path}: file does not exist")
    with open(path) as f:
        text = f.read()
    if text.startswith("%YAML"):  # OpenCV's header, which PyYAML refuses
        text = text.split("\n", 1)[1] if "\n" in text else ""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise SimDataError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(data, dict):
        raise SimDataError(f"{path}: expected a YAML map")
    return data


def _numbers(path: str, data: Dict, key: str, count: int) -> List[float]:
    value = data.get(key)
    if not isinstance(value, list) or len(value) != count:
        raise SimDataError(f"{path}: key '{key}' must be a list of {count} numbers, got {value!r}")
    try:  # PyYAML (YAML 1.1) reads an exponent without a dot, 2e-05, as a string
        numbers = [float(v) for v in value if not isinstance(v, bool)]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != count or not np.all(np.isfinite(numbers)):
        raise SimDataError(f"{path}: key '{key}' must be a list of {count} numbers, got {value!r}")
    return numbers


def load_calibration(path: str) -> Calibration:
    data = _read_yaml(path)
    if data.get("camera_model", "pinhole") != "pinhole":
        raise SimDataError(f"{path}: key 'camera_model' must be pinhole, got {data.get('camera_model')!r}")
    if data.get("distortion_model") != "radial-tangential":
        raise SimDataError(f"{path}: key 'distortion_model' must be radial-tangential, "
                           f"got {data.get('distortion_model')!r}")
    fu, fv, cu, cv = _numbers(path, data, "intrinsics", 4)
    dist = np.array(_numbers(path, data, "distortion_coefficients", 4))
    w, h = _numbers(path, data, "resolution", 2)
    if fu <= 0 or fv <= 0 or w < 1 or h < 1 or w != int(w) or h != int(h):
        raise SimDataError(f"{path}: intrinsics {fu, fv, cu, cv} / resolution {w, h} are not a valid camera")
    K = np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1]], np.float64)
    return Calibration(K, dist, int(w), int(h))


def quaternion_to_rotation(w: float, x: float, y: float, z: float) -> np.ndarray:
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _read_csv_rows(path: str, columns: int) -> List[Tuple[int, List[str]]]:
    """(line number, fields) of every data row; '#' lines are comments (the header)."""
    if not os.path.isfile(path):
        raise SimDataError(f"{path}: file does not exist")
    rows = []
    with open(path, newline="") as f:
        for number, fields in enumerate(csv.reader(f), 1):
            if not fields or fields[0].lstrip().startswith("#"):
                continue
            if len(fields) != columns:
                raise SimDataError(f"{path}:{number}: expected {columns} comma-separated fields, got {len(fields)}")
            rows.append((number, [s.strip() for s in fields]))
    if not rows:
        raise SimDataError(f"{path}: no data rows")
    return rows


@dataclass
class SimCamera:
    """One camera of one simulated sequence: frames in time order with their exact poses."""

    sequence: str
    calibration: Calibration
    timestamps: np.ndarray  # [F] int64 ns
    images: List[str]
    depths: List[str]
    R_wc: np.ndarray  # [F,3,3]
    p_wc: np.ndarray  # [F,3]
    _depth_cache: Dict[int, np.ndarray] = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return len(self.timestamps)

    def _read_checked(self, path: str, dtype, what: str) -> np.ndarray:
        """A single-channel image of `dtype` with the calibration's size, or SimDataError naming the file."""
        img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        if img is None or img.ndim != 2 or img.dtype != dtype:
            raise SimDataError(f"{path}: not {what}")
        if img.shape != (self.calibration.height, self.calibration.width):
            raise SimDataError(f"{path}: {img.shape[1]}x{img.shape[0]}, the calibration says "
                               f"{self.calibration.width}x{self.calibration.height}")
        return img

    def image(self, i: int) -> np.ndarray:
        return self._read_checked(self.images[i], np.uint8, "an 8-bit single-channel image")

    def depth(self, i: int) -> np.ndarray:
        """Metres along the optical axis, 0 where there is no surface (cached: pairs reuse frames)."""
        if i not in self._depth_cache:
            d = self._read_checked(self.depths[i], np.uint16, "a 16-bit single-channel PNG")
            if len(self._depth_cache) > 64:
                self._depth_cache.clear()
            self._depth_cache[i] = d.astype(np.float32) * 1e-3
        return self._depth_cache[i]


def load_camera(sequence_dir: str, camera: str = "cam0") -> SimCamera:
    """Images, depth, poses and calibration of one camera; checks that every file is there."""
    cam_dir = os.path.join(sequence_dir, "mav0", camera)
    calibration = load_calibration(os.path.join(cam_dir, "sensor.yaml"))
    image_csv = os.path.join(cam_dir, "data.csv")
    depth_csv = os.path.join(cam_dir, "depth", "data.csv")
    if not os.path.isfile(depth_csv):
        raise SimDataError(f"{depth_csv}: file does not exist (generate the sequence with `supervins sim --depth`)")
    images = {}
    for number, (stamp, name) in _read_csv_rows(image_csv, 2):
        try:
            images[int(stamp)] = os.path.join(cam_dir, "data", name)
        except ValueError:
            raise SimDataError(f"{image_csv}:{number}: timestamp '{stamp}' is not an integer") from None
    stamps, image_paths, depth_paths, Rs, ps = [], [], [], [], []
    for number, fields in _read_csv_rows(depth_csv, 9):
        try:
            stamp = int(fields[0])
            values = [float(v) for v in fields[2:]]
        except ValueError:
            raise SimDataError(f"{depth_csv}:{number}: expected an integer timestamp, a file name and 7 numbers") \
                from None
        if not np.all(np.isfinite(values)):
            raise SimDataError(f"{depth_csv}:{number}: pose is not finite")
        q = np.array(values[3:])
        if abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise SimDataError(f"{depth_csv}:{number}: quaternion norm {np.linalg.norm(q):.6f} is not 1")
        if stamps and stamp <= stamps[-1]:
            raise SimDataError(f"{depth_csv}:{number}: timestamp {stamp} does not increase")
        if stamp not in images:
            raise SimDataError(f"{depth_csv}:{number}: timestamp {stamp} has no image in {image_csv}")
        depth_path = os.path.join(cam_dir, "depth", "data", fields[1])
        for path in (images[stamp], depth_path):
            if not os.path.isfile(path):
                raise SimDataError(f"{path}: file does not exist (listed in {depth_csv}:{number})")
        stamps.append(stamp)
        image_paths.append(images[stamp])
        depth_paths.append(depth_path)
        ps.append(values[:3])
        Rs.append(quaternion_to_rotation(*q))
    return SimCamera(os.path.basename(os.path.normpath(sequence_dir)), calibration, np.array(stamps, np.int64),
                     image_paths, depth_paths, np.array(Rs), np.array(ps))


def find_sequences(root: str) -> List[str]:
    """Sequence folders (with mav0/) under root, or root itself."""
    if os.path.isdir(os.path.join(root, "mav0")):
        return [root]
    if not os.path.isdir(root):
        raise SimDataError(f"{root}: folder does not exist")
    found = sorted(os.path.join(root, d) for d in os.listdir(root) if os.path.isdir(os.path.join(root, d, "mav0")))
    if not found:
        raise SimDataError(f"{root}: no simulator sequence (a folder with mav0/) in it")
    return found


def _nearest(depth: np.ndarray, pix: np.ndarray) -> np.ndarray:
    u = np.clip(np.rint(pix[:, 0]).astype(int), 0, depth.shape[1] - 1)
    v = np.clip(np.rint(pix[:, 1]).astype(int), 0, depth.shape[0] - 1)
    return depth[v, u]


def _depth_at_keypoints(depth: np.ndarray, pix: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Nearest-pixel depth [N] and whether it is usable: a surface, no depth edge in the 3x3."""
    h, w = depth.shape
    u = np.clip(np.rint(pix[:, 0]).astype(int), 0, w - 1)
    v = np.clip(np.rint(pix[:, 1]).astype(int), 0, h - 1)
    z = depth[v, u]
    lo = np.full(len(pix), np.inf, np.float32)
    hi = np.zeros(len(pix), np.float32)
    for dv in (-1, 0, 1):
        for du in (-1, 0, 1):
            n = depth[np.clip(v + dv, 0, h - 1), np.clip(u + du, 0, w - 1)]
            lo, hi = np.minimum(lo, n), np.maximum(hi, n)
    usable = (z > 0) & (lo > 0) & (hi - lo <= depth_tolerance(z))
    return z, usable


def project_into(cam_a: SimCamera, a: int, cam_b: SimCamera, b: int, pix: np.ndarray,
                 transform: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Where the points at pixels pix [N,2] of frame a land in frame b: pixels [N,2] and a status
    [N] (VISIBLE, OUTSIDE: behind the camera or off the image, OCCLUDED: a nearer surface of b's
    depth hides it, UNKNOWN: no usable depth in a). transform overrides T_b_a (tests)."""
    za, usable = _depth_at_keypoints(cam_a.depth(a), pix)
    status = np.full(len(pix), UNKNOWN, np.int64)
    out = np.full((len(pix), 2), np.nan)
    if not usable.any():
        return out, status
    R, t = transform if transform is not None else _relative(cam_a, a, cam_b, b)
    pts_b = cam_a.calibration.unproject(pix[usable], za[usable]) @ R.T + t
    zb = pts_b[:, 2]
    front = zb > 1e-3
    proj = np.full((len(pts_b), 2), np.nan)
    proj[front] = cam_b.calibration.project(pts_b[front])
    cal = cam_b.calibration
    inside = front & (proj[:, 0] >= 0) & (proj[:, 0] <= cal.width - 1) & (proj[:, 1] >= 0) & \
        (proj[:, 1] <= cal.height - 1)
    st = np.full(len(pts_b), OUTSIDE, np.int64)
    if inside.any():
        depth_b = cam_b.depth(b)
        q = proj[inside]
        u0 = np.clip(np.floor(q[:, 0]).astype(int), 0, cal.width - 2)
        v0 = np.clip(np.floor(q[:, 1]).astype(int), 0, cal.height - 2)
        z = zb[inside]
        agree = np.zeros(len(q), bool)
        nearer = np.ones(len(q), bool)
        # The 4 pixels around the projection: visible when one of them agrees (the projection may
        # sit next to a depth edge), occluded when all are a nearer surface, else unknown.
        for dv in (0, 1):
            for du in (0, 1):
                d = depth_b[v0 + dv, u0 + du]
                tol = depth_tolerance(z)
                agree |= (d > 0) & (np.abs(d - z) <= tol)
                nearer &= (d > 0) & (d < z - tol)
        st_in = np.where(agree, VISIBLE, np.where(nearer, OCCLUDED, UNKNOWN))
        st[inside] = st_in
    out[usable] = proj
    status[usable] = st
    return out, status


def _relative(cam_a: SimCamera, a: int, cam_b: SimCamera, b: int) -> Tuple[np.ndarray, np.ndarray]:
    R = cam_b.R_wc[b].T @ cam_a.R_wc[a]
    t = cam_b.R_wc[b].T @ (cam_a.p_wc[a] - cam_b.p_wc[b])
    return R, t


def ground_truth_matches(cam: SimCamera, a: int, b: int, k0: torch.Tensor, k1: torch.Tensor,
                         match_px: float = 3.0, unmatched_px: float = 5.0,
                         transform: Optional[Tuple[np.ndarray, np.ndarray]] = None):
    """Labels of keypoints k0 (frame a) and k1 (frame b) of one camera: matches0 [M], matches1 [N]
    (index, -1 unmatchable, -2 ignore), as features.ground_truth_matches for homography pairs."""
    p01, s0 = project_into(cam, a, cam, b, k0.numpy().astype(np.float64), transform)
    inverse = None
    if transform is not None:
        inverse = (transform[0].T, -transform[0].T @ transform[1])
    p10, s1 = project_into(cam, b, cam, a, k1.numpy().astype(np.float64), inverse)

    def t(x):
        return torch.from_numpy(x)

    return features.labels_from_projections(
        k0, k1, t(p01).float(), t(p10).float(), t((s0 == OUTSIDE) | (s0 == OCCLUDED)),
        t((s1 == OUTSIDE) | (s1 == OCCLUDED)), t(s0 == UNKNOWN), t(s1 == UNKNOWN), match_px, unmatched_px)


def overlap(cam: SimCamera, a: int, b: int, step: int = 24) -> float:
    """Fraction of a grid of frame a's pixels that are visible in frame b."""
    cal = cam.calibration
    u, v = np.meshgrid(np.arange(step // 2, cal.width, step), np.arange(step // 2, cal.height, step))
    _, status = project_into(cam, a, cam, b, np.stack([u.ravel(), v.ravel()], 1).astype(np.float64))
    return float(np.mean(status == VISIBLE))


@dataclass
class PairSampler:
    """Frame pairs with VIO's motion statistics: with probability near_p a gap of 1-3 frames (the
    front end's frame-to-frame matching at 20 Hz, gap 1 most often), otherwise 4-max_gap frames
    (re-detection after a loss, loop-like views); either direction in time; resampled until the
    pair's overlap reaches min_overlap."""

    cameras: List[SimCamera]
    near_p: float = 0.8
    near_gap_weights: Tuple[float, float, float] = (0.5, 0.3, 0.2)
    max_gap: int = 40
    min_overlap: float = 0.3
    max_tries: int = 50
    _overlap_cache: Dict[Tuple[int, int, int], float] = field(default_factory=dict, repr=False)

    def sample(self, rng: np.random.Generator) -> Tuple[SimCamera, int, int]:
        for _ in range(self.max_tries):
            c = int(rng.integers(len(self.cameras)))
            cam = self.cameras[c]
            if rng.uniform() < self.near_p:
                gap = 1 + int(rng.choice(3, p=np.array(self.near_gap_weights) / sum(self.near_gap_weights)))
            else:
                gap = int(rng.integers(4, self.max_gap + 1))
            if gap >= len(cam):
                continue
            a = int(rng.integers(0, len(cam) - gap))
            b = a + gap
            if rng.uniform() < 0.5:
                a, b = b, a
            key = (c, a, b)
            if key not in self._overlap_cache:
                self._overlap_cache[key] = overlap(cam, a, b)
            if self._overlap_cache[key] >= self.min_overlap:
                return cam, a, b
        raise SimDataError(f"no pair with overlap >= {self.min_overlap} in {self.max_tries} tries "
                           f"(sequences {[c.sequence for c in self.cameras]})")


def load_cameras(root: str, camera: str = "cam0") -> List[SimCamera]:
    return [load_camera(s, camera) for s in find_sequences(root)]
