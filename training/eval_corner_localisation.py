#!/usr/bin/python3
"""Localisation error of SuperPoint keypoints to exactly known corners (issue 15), before and after
the sub-pixel refinement.

    /usr/bin/python3 training/eval_corner_localisation.py [--images 24] [--seed 15] [--json out.json]
    make bench-corners

Renders synthetic 752x480 frames (EuRoC's size) whose corners are known exactly: checkerboards and
polygons, each warped by a random homography, drawn at 8x with 4 fractional bits of vertex
precision (cv2.fillPoly's `shift`) and area-averaged down (anti-aliasing by supersampling), then a
slight blur (sigma 0.6) and noise (sigma 2 grey levels). Labels: checkerboard grid points (X and T
junctions, the board's outer corners) and polygon vertices, in the pixel-centre convention (pixel
(x, y) is centred at integer x, y). Only corners at least 12 px from any other corner are kept, so
the nearest label is unambiguous.

Each image runs through the PyTorch reference SuperPoint (training/supervins_models, the C++
engine's twin; tests/nn hold the two to 1e-4) with the shipped weights and their detector settings
(threshold and NMS radius from the weights' metadata, at most `--max-keypoints` per image):

* at full resolution (the network sees 752x480), and
* at the run resolution (the image resized with INTER_AREA to a long side of `--run-long-side`,
  376 as `learned_long_side` in config/*_superpoint.yaml, keypoints mapped back to full-resolution
  pixels as src/supervins/frontend/learned_extractor.cpp does); errors are in full-resolution px.

For every refinement in REFINEMENTS (none; quadratic on the score map, 3x3 and 5x5; corner, i.e.
cv2.cornerSubPix on the network's input image, 5x5 to 9x9) it prints the median and mean distance
of each keypoint within 3 px of a labelled corner to that corner, their count, and the mean offset
(bias); and, per labelled corner, the distance to its nearest keypoint (corners with one within
3 px: "found"), which counts a corner once however many keypoints a refinement pulls onto it.
Keypoints farther than 3 px from every label are not corners of the drawing (texture of
the blur/noise, edge points) and are left out, as in training/check_evaluation.py.
"""

import argparse
import json
import os
import sys

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import common  # noqa: E402

WIDTH, HEIGHT = 752, 480
SCALE = 8  # supersampling factor
SHIFT = 4  # fractional bits of the vertices given to cv2.fillPoly
MATCH_PX = 3.0
MIN_SEPARATION_PX = 12.0
# (SuperPointConfig::subpixel, subpixel_window) measured
REFINEMENTS = (("none", 0), ("quadratic", 3), ("quadratic", 5), ("corner", 5), ("corner", 7), ("corner", 9))


def _fixed(points: np.ndarray) -> np.ndarray:
    """Full-resolution pixel coordinates -> fillPoly's fixed-point coordinates at SCALE.

    Pixel x (centre at x) covers [x - 0.5, x + 0.5]; at SCALE it covers SCALE pixels whose centres
    lie at SCALE * x + (SCALE - 1) / 2 + k - (SCALE - 1) / 2, so u maps to SCALE * u + (SCALE - 1) / 2.
    """
    return np.round((points * SCALE + (SCALE - 1) / 2) * (1 << SHIFT)).astype(np.int32)


def _random_homography(rng: np.random.Generator, centre: np.ndarray, size: float) -> np.ndarray:
    """Maps the unit square [0,1]^2 to a perspective quadrilateral of about `size` px around `centre`."""
    src = np.float32([[0, 0], [1, 0], [1, 1], [0, 1]])
    angle = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    square = (np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * size) @ rot.T
    dst = np.float32(centre + square + rng.uniform(-0.15, 0.15, (4, 2)) * size)
    return cv2.getPerspectiveTransform(src, dst).astype(np.float64)


def _warp(points: np.ndarray, H: np.ndarray) -> np.ndarray:
    p = np.c_[points, np.ones(len(points))] @ H.T
    return p[:, :2] / p[:, 2:]


def render(rng: np.random.Generator):
    """One 752x480 uint8 image and its exact corners [N,2] (x, y)."""
    big = np.full((HEIGHT * SCALE, WIDTH * SCALE), 0, np.uint8)
    background = float(rng.uniform(60, 190))
    img = np.full((HEIGHT * SCALE, WIDTH * SCALE), background, np.float32)
    corners = []
    # A coarse grid of slots, one shape each, so that shapes do not cover each other's corners.
    slots = [(x, y) for x in np.linspace(110, WIDTH - 110, 4) for y in np.linspace(110, HEIGHT - 110, 2)]
    for cx, cy in slots:
        centre = np.array([cx, cy]) + rng.uniform(-15, 15, 2)
        size = rng.uniform(110, 150)
        H = _random_homography(rng, centre, size)
        if rng.random() < 0.5:  # checkerboard: alternate cells in two grey levels
            n = int(rng.integers(2, 5))
            grid = np.stack(np.meshgrid(np.arange(n + 1), np.arange(n + 1)), -1).reshape(-1, 2) / n
            pts = _warp(grid.astype(np.float64), H).reshape(n + 1, n + 1, 2)
            dark, light = float(rng.uniform(0, 70)), float(rng.uniform(180, 255))
            for parity, colour in ((0, dark), (1, light)):
                big[:] = 0
                quads = [_fixed(np.stack([pts[r, c], pts[r, c + 1], pts[r + 1, c + 1], pts[r + 1, c]]))
                         for r in range(n) for c in range(n) if (r + c) % 2 == parity]
                cv2.fillPoly(big, quads, 255, cv2.LINE_8, SHIFT)
                a = big.astype(np.float32) / 255.0
                img = img * (1 - a) + colour * a
            corners.extend(pts.reshape(-1, 2))
        else:  # a convex-ish polygon of 3-6 vertices with no flat vertex
            k = int(rng.integers(3, 7))
            angles = np.sort(rng.uniform(0, 2 * np.pi, k))
            if np.max(np.diff(np.r_[angles, angles[0] + 2 * np.pi])) > 0.75 * 2 * np.pi:
                continue
            unit = 0.5 + 0.45 * np.stack([np.cos(angles), np.sin(angles)], 1) * rng.uniform(0.6, 1.0, (k, 1))
            verts = _warp(unit, H)
            keep = []
            for i in range(k):
                u, v = verts[i - 1] - verts[i], verts[(i + 1) % k] - verts[i]
                if np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v) + 1e-9) > -0.9:
                    keep.append(i)
            verts = verts[keep]
            if len(verts) < 3:
                continue
            big[:] = 0
            cv2.fillPoly(big, [_fixed(verts)], 255, cv2.LINE_8, SHIFT)
            a = big.astype(np.float32) / 255.0
            colour = float(np.clip(background + rng.choice([-1, 1]) * rng.uniform(50, 110), 0, 255))
            img = img * (1 - a) + colour * a
            corners.extend(verts)
    small = cv2.resize(img, (WIDTH, HEIGHT), interpolation=cv2.INTER_AREA)
    small = cv2.GaussianBlur(small, (0, 0), 0.6)
    small = np.clip(np.round(small + rng.normal(0, 2.0, small.shape)), 0, 255).astype(np.uint8)
    corners = np.array(corners, np.float64).reshape(-1, 2)
    inside = (corners[:, 0] >= 8) & (corners[:, 0] <= WIDTH - 9) & (corners[:, 1] >= 8) & (corners[:, 1] <= HEIGHT - 9)
    corners = corners[inside]
    d = np.linalg.norm(corners[:, None] - corners[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return small, corners[d.min(1) >= MIN_SEPARATION_PX]


def load_superpoint(path: str, max_keypoints: int, method: str, window: int) -> sm.SuperPoint:
    state = {k: torch.from_numpy(v) for k, v in sm.load_file(path).items()}
    meta = sm.safetensors_io.load_metadata(path)
    widths = [state[f"{n}.weight"].shape[0] for n in ("conv1a", "conv2a", "conv3a", "conv4a", "convPa")]
    net = sm.SuperPoint(widths=widths, descriptor_dim=state["convDb.weight"].shape[0],
                        keypoint_threshold=float(meta.get("keypoint_threshold", 0.005)),
                        nms_radius=int(meta.get("nms_radius", 4)), max_keypoints=max_keypoints,
                        subpixel=method, subpixel_window=window)
    net.load_state_dict(state)
    return net.eval()


def detect(net: sm.SuperPoint, img: np.ndarray, long_side: int) -> np.ndarray:
    """Keypoints [N,2] in full-resolution pixels, the network run at `long_side` (0: full size)."""
    h, w = img.shape
    if long_side > 0 and long_side < max(h, w):
        s = long_side / max(h, w)
        size = (int(round(w * s)), int(round(h * s)))
        net_img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    else:
        net_img = img
    k = net(torch.from_numpy(net_img.astype(np.float32) / 255.0)[None, None])["keypoints"][0].numpy().astype(np.float64)
    sx, sy = w / net_img.shape[1], h / net_img.shape[0]
    return np.c_[(k[:, 0] + 0.5) * sx - 0.5, (k[:, 1] + 0.5) * sy - 0.5]


def errors(keypoints: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Offsets [M,2] keypoint - nearest corner, for keypoints within MATCH_PX of a corner."""
    if len(keypoints) == 0 or len(corners) == 0:
        return np.zeros((0, 2))
    d = np.linalg.norm(keypoints[:, None] - corners[None], axis=2)
    j = d.argmin(1)
    near = d[np.arange(len(keypoints)), j] <= MATCH_PX
    return keypoints[near] - corners[j[near]]


def corner_errors(keypoints: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distance of each corner to its nearest keypoint, for corners with a keypoint within MATCH_PX."""
    if len(keypoints) == 0 or len(corners) == 0:
        return np.zeros(0)
    d = np.linalg.norm(corners[:, None] - keypoints[None], axis=2).min(1)
    return d[d <= MATCH_PX]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--superpoint", default=os.path.join(common.REPO_DIR, "models", "superpoint_supervins.safetensors"))
    parser.add_argument("--images", type=int, default=24)
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument("--max-keypoints", type=int, default=400)
    parser.add_argument("--run-long-side", type=int, default=376)
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    frames = [render(rng) for _ in range(args.images)]
    n_corners = sum(len(c) for _, c in frames)
    print(f"{args.images} images {WIDTH}x{HEIGHT}, {n_corners} exact corners, weights {os.path.basename(args.superpoint)}")
    results = []
    for long_side, label in ((0, f"full {WIDTH}x{HEIGHT}"), (args.run_long_side, f"run long side {args.run_long_side}")):
        for method, window in REFINEMENTS:
            net = load_superpoint(args.superpoint, args.max_keypoints, method, window)
            detected = [detect(net, img, long_side) for img, _ in frames]
            off = np.concatenate([errors(k, c) for k, (_, c) in zip(detected, frames)])
            dist = np.linalg.norm(off, axis=1)
            per_corner = np.concatenate([corner_errors(k, c) for k, (_, c) in zip(detected, frames)])
            row = {"resolution": label, "long_side": long_side, "subpixel": method, "subpixel_window": window, "keypoints_near_corners": len(off),
                   "corners": n_corners, "median_px": float(np.median(dist)), "mean_px": float(np.mean(dist)),
                   "within_0.5px": float(np.mean(dist <= 0.5)), "within_1px": float(np.mean(dist <= 1.0)),
                   "bias_x": float(off[:, 0].mean()), "bias_y": float(off[:, 1].mean()),
                   "corners_found": len(per_corner), "corner_median_px": float(np.median(per_corner))}
            results.append(row)
            name = "none" if method == "none" else f"{method} {window}x{window}"
            print(f"{label:20s} {name:15s}: {len(off):4d} keypoints "
                  f"near corners, median {row['median_px']:.3f} px, mean {row['mean_px']:.3f} px, "
                  f"<=0.5 px {row['within_0.5px']:.2f}, <=1 px {row['within_1px']:.2f}, "
                  f"bias ({row['bias_x']:+.2f}, {row['bias_y']:+.2f}); {len(per_corner)} corners found, "
                  f"median {row['corner_median_px']:.3f} px", flush=True)
    if args.json:
        common.write_json_atomically(args.json, {"images": args.images, "seed": args.seed, "results": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
