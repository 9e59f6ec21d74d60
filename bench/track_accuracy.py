#!/usr/bin/python3
"""How far KLT tracks drift from the truth: every track of a simulated sequence against the
simulator's depth ground truth (issue 21 diagnostic).

Tracks features through cam0 as the classical front end does (Shi-Tomasi corners, at most
`--max-cnt` of them `--min-dist` px apart; OpenCV's pyramidal LK with a 21x21 window, 3 levels,
30 iterations / 0.01 px, and the 0.5 px forward-backward check; no fundamental-matrix RANSAC)
and, for every track whose first observation lies on a smooth surface (a 3x3 depth neighbourhood
within 2 %), back-projects that observation with the depth image to a 3-D point and compares
each later observation with the point's true projection (camera poses from camN/depth/data.csv).
An observation counts while the point is visible there (the depth image agrees within 3 %); the
track's errors stop at its first occluded observation.

Prints one JSON object: per track age (frames since the first observation) the median, RMS and
90th percentile of the error norm [px] and its mean vector, and the mean error along the true
image motion (negative: the track lags), across it, and along the radius from the principal
point. With `--anchor N`, each track is refined after the frame-to-frame step by LK from the
image where it was last anchored (re-anchored every N frames or when the refinement moves it
more than 2 px): it tells drift accumulated from frame to frame from error that the appearance
change itself causes. With `--affine-anchor`, each track is instead aligned after the
frame-to-frame step with the patch of its first observation under an affine warp (OpenCV's ECC,
21x21 px, zero-mean normalised), dropped when the correlation falls below 0.7 and re-anchored
where the alignment fails or moves it more than 2 px: the method of the tracker's
`klt_anchor_refine` (src/supervins/features/anchor_patch_refiner.h), through ECC.

  supervins sim --suite bench/suites/sim_difficult.yaml --out SEQS --depth
  /usr/bin/python3 bench/track_accuracy.py SEQS/MH04_dark [--frames 600] [--json out.json]

Needs the sequence written with `--depth` (cam0/depth/). Exit status: 0, 1 for a missing or
unreadable input (the message names the path), 2 for a bad command line.
"""
import argparse
import csv
import json
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drift_analysis import quat_to_rot  # noqa: E402

AGES = [1, 2, 3, 5, 8, 10, 15, 20, 30, 40]
LK_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.01)
LK_WINDOW = (21, 21)
LK_LEVELS = 3
MAX_BACKWARD_PX = 0.5
SMOOTH_DEPTH = 0.02  # the first observation's 3x3 depth neighbourhood spread, relative
VISIBLE_DEPTH = 0.03  # a later observation's true depth against the depth image there, relative


AFFINE_HALF = 10  # the anchor patch is 21x21 px
AFFINE_MARGIN = 4  # search crop: the patch plus this many px each side
AFFINE_MIN_CORRELATION = 0.7
AFFINE_MAX_SHIFT_PX = 2.0
AFFINE_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.001)


def affine_anchor_patch(img_f, uv):
    return cv2.getRectSubPix(img_f, (2 * AFFINE_HALF + 1, 2 * AFFINE_HALF + 1), uv)


def affine_refine(patch, img_f, uv):
    """('refined', uv), ('reanchor', None) or ('drop', None): `patch` aligned with `img_f` around uv."""
    side = 2 * (AFFINE_HALF + AFFINE_MARGIN) + 1
    crop = cv2.getRectSubPix(img_f, (side, side), uv)
    warp = np.array([[1, 0, AFFINE_MARGIN], [0, 1, AFFINE_MARGIN]], np.float32)
    try:
        cc, warp = cv2.findTransformECC(patch, crop, warp, cv2.MOTION_AFFINE, AFFINE_CRITERIA, None, 1)
    except cv2.error:
        return "reanchor", None
    if cc < AFFINE_MIN_CORRELATION:
        return "drop", None
    h, c = AFFINE_HALF, AFFINE_HALF + AFFINE_MARGIN
    du = warp[0, 0] * h + warp[0, 1] * h + warp[0, 2] - c
    dv = warp[1, 0] * h + warp[1, 1] * h + warp[1, 2] - c
    if not np.isfinite(du + dv) or np.hypot(du, dv) > AFFINE_MAX_SHIFT_PX:
        return "reanchor", None
    return "refined", (uv[0] + float(du), uv[1] + float(dv))


class InputError(Exception):
    pass


def read_camera(cam_dir):
    path = os.path.join(cam_dir, "sensor.yaml")
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    values = {}
    for n, line in enumerate(open(path), 1):
        for key in ("intrinsics", "distortion_coefficients"):
            if line.startswith(key + ":"):
                try:
                    values[key] = [float(v) for v in line.split("[")[1].split("]")[0].split(",")]
                except (IndexError, ValueError):
                    raise InputError(f"{path}:{n}: '{key}' is not a list of numbers")
    for key, size in (("intrinsics", 4), ("distortion_coefficients", 4)):
        if len(values.get(key, [])) != size:
            raise InputError(f"{path}: key '{key}' needs {size} numbers")
    fu, fv, cu, cv = values["intrinsics"]
    return np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1]]), np.array(values["distortion_coefficients"])


def read_depth_rows(cam_dir):
    path = os.path.join(cam_dir, "depth", "data.csv")
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file (generate the sequence with `supervins sim --depth`)")
    rows = []
    for n, r in enumerate(csv.reader(open(path)), 1):
        if not r or r[0].startswith("#"):
            continue
        try:
            R = quat_to_rot(*map(float, r[5:9]))
            p = np.array([float(v) for v in r[2:5]])
        except (IndexError, ValueError):
            raise InputError(f"{path}:{n}: expected timestamp, filename, p_WC (3), q_WC (w, x, y, z)")
        rows.append((r[1].strip(), R, p))
    if len(rows) < 2:
        raise InputError(f"{path}: fewer than two images")
    return rows


def read_image(path, flags):
    img = cv2.imread(path, flags)
    if img is None:
        raise InputError(f"{path}: cannot read the image")
    return img


def project(P_c, K, D):
    uv, _ = cv2.projectPoints(P_c.reshape(1, 1, 3), np.zeros(3), np.zeros(3), K, D)
    return uv[0, 0]


def unproject(u, v, K, D):
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14)
    xy = cv2.undistortPointsIter(np.array([[[u, v]]], np.float64), K, D, None, None, criteria)[0, 0]
    return np.array([xy[0], xy[1], 1.0])


def bilinear(img, u, v):
    x0, y0 = int(np.floor(u)), int(np.floor(v))
    ax, ay = u - x0, v - y0
    return (img[y0, x0] * (1 - ax) * (1 - ay) + img[y0, x0 + 1] * ax * (1 - ay) +
            img[y0 + 1, x0] * (1 - ax) * ay + img[y0 + 1, x0 + 1] * ax * ay)


def smooth_surface_point(depth, u, v, K, D):
    """The 3-D point [camera frame] that pixel (u, v) sees, or None when it lies near the border or
    on a depth edge (its 3x3 depth neighbourhood spreads by more than SMOOTH_DEPTH)."""
    iu, iv = int(round(u)), int(round(v))
    if not (1 <= iu < depth.shape[1] - 2 and 1 <= iv < depth.shape[0] - 2):
        return None
    patch = depth[iv - 1:iv + 2, iu - 1:iu + 2]
    z = depth[iv, iu]
    if z <= 0 or patch.min() <= 0 or patch.max() - patch.min() > SMOOTH_DEPTH * z:
        return None
    return bilinear(depth, u, v) * unproject(u, v, K, D)


def track_sequence(seq, frames=0, max_cnt=150, min_dist=30, anchor=0, pairs=None, affine=False):
    """Returns (tracks, anchor counts): tracks as dicts with the world point, first frame and
    the observations (frame, observed uv, true uv, visible). With a list `pairs`, every visible
    observation is also matched into cam1 as the stereo front end does (from the tracked cam0
    position) and (age, cam0 error u, v, cam1 error u, v) appended to it, both errors against
    the track's true point: does the cam1 match share the cam0 track's error?"""
    cam_dir = os.path.join(seq, "mav0", "cam0")
    K, D = read_camera(cam_dir)
    rows = read_depth_rows(cam_dir)
    if pairs is not None:
        cam1_dir = os.path.join(seq, "mav0", "cam1")
        K1, D1 = read_camera(cam1_dir)
        rows1 = read_depth_rows(cam1_dir)
        if len(rows1) < len(rows) or any(a[0] != b[0] for a, b in zip(rows, rows1)):
            raise InputError(f"{cam1_dir}/depth/data.csv: its images are not cam0's")
    if frames:
        rows = rows[:frames]
    tracks, active, anchors, images = {}, {}, {}, {}
    anchor_counts = {"refined": 0, "reanchored": 0, "dropped": 0}
    patches = {}  # affine: each track's anchor patch
    next_id = 0
    prev = None
    for f, (name, R, p) in enumerate(rows):
        img = read_image(os.path.join(cam_dir, "data", name), cv2.IMREAD_GRAYSCALE)
        img_f = img.astype(np.float32) if affine else None
        depth = read_image(os.path.join(cam_dir, "depth", "data", name), cv2.IMREAD_UNCHANGED).astype(np.float64) * 1e-3
        if prev is not None and active:
            ids = list(active)
            p0 = np.array([active[i] for i in ids], np.float32).reshape(-1, 1, 2)
            p1, st, _ = cv2.calcOpticalFlowPyrLK(prev, img, p0, None, winSize=LK_WINDOW, maxLevel=LK_LEVELS,
                                                 criteria=LK_CRITERIA)
            pb, stb, _ = cv2.calcOpticalFlowPyrLK(img, prev, p1, p0.copy(), winSize=LK_WINDOW, maxLevel=1,
                                                  criteria=LK_CRITERIA, flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
            kept = {}
            for k, i in enumerate(ids):
                u, v = p1[k, 0]
                if not st[k, 0] or not stb[k, 0] or np.linalg.norm(pb[k, 0] - p0[k, 0]) > MAX_BACKWARD_PX:
                    continue
                if 1 <= u < img.shape[1] - 2 and 1 <= v < img.shape[0] - 2:
                    kept[i] = (float(u), float(v))
            active = kept
            if affine:
                for i in list(active):
                    outcome, uv = affine_refine(patches[i], img_f, active[i])
                    if outcome == "refined":
                        active[i] = uv
                        anchor_counts["refined"] += 1
                    elif outcome == "drop":
                        del active[i]
                        anchor_counts["dropped"] += 1
                    else:
                        patches[i] = affine_anchor_patch(img_f, active[i])
                        anchor_counts["reanchored"] += 1
                patches = {i: q for i, q in patches.items() if i in active}
            if anchor:
                by_anchor = {}
                for i in active:
                    by_anchor.setdefault(anchors[i][0], []).append(i)
                for af, group in by_anchor.items():
                    a0 = np.array([anchors[i][1] for i in group], np.float32).reshape(-1, 1, 2)
                    guess = np.array([active[i] for i in group], np.float32).reshape(-1, 1, 2)
                    refined, st2, _ = cv2.calcOpticalFlowPyrLK(images[af], img, a0, guess.copy(), winSize=LK_WINDOW,
                                                               maxLevel=1, criteria=LK_CRITERIA,
                                                               flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
                    for k, i in enumerate(group):
                        if st2[k, 0] and np.linalg.norm(refined[k, 0] - guess[k, 0]) < 2.0:
                            active[i] = (float(refined[k, 0, 0]), float(refined[k, 0, 1]))
                            anchor_counts["refined"] += 1
                        else:
                            anchors[i] = (f, active[i])
                            anchor_counts["reanchored"] += 1
                        if f - anchors[i][0] >= anchor:
                            anchors[i] = (f, active[i])
                anchors = {i: a for i, a in anchors.items() if i in active}
            for i, (u, v) in active.items():
                tr = tracks.get(i)
                if tr is None:
                    continue
                P_c = R.T @ (tr["P_w"] - p)
                if P_c[2] < 0.1:
                    tr["obs"].append((f, u, v, None, None, False))
                    tr["occluded"] = True
                    continue
                pu, pv = project(P_c, K, D)
                iu, iv = int(round(pu)), int(round(pv))
                visible = (0 <= iu < depth.shape[1] and 0 <= iv < depth.shape[0] and depth[iv, iu] > 0 and
                           abs(depth[iv, iu] - P_c[2]) < VISIBLE_DEPTH * P_c[2])
                tr["obs"].append((f, u, v, float(pu), float(pv), bool(visible)))
                tr["occluded"] |= not visible  # the track's errors stop at its first occluded observation
            if pairs is not None:
                right = read_image(os.path.join(seq, "mav0", "cam1", "data", name), cv2.IMREAD_GRAYSCALE)
                _, R1, p1 = rows1[f]
                ids, left_pts, truth0, truth1 = [], [], [], []
                for i, (u, v) in active.items():
                    tr = tracks.get(i)
                    if tr is None or tr["occluded"] or not tr["obs"] or tr["obs"][-1][0] != f:
                        continue
                    P_c1 = R1.T @ (tr["P_w"] - p1)
                    if P_c1[2] < 0.1:
                        continue
                    ids.append(i)
                    left_pts.append((u, v))
                    truth0.append(tr["obs"][-1][3:5])
                    truth1.append(project(P_c1, K1, D1))
                if ids:
                    p_l = np.array(left_pts, np.float32).reshape(-1, 1, 2)
                    p_r, st, _ = cv2.calcOpticalFlowPyrLK(img, right, p_l, None, winSize=LK_WINDOW, maxLevel=LK_LEVELS,
                                                          criteria=LK_CRITERIA)
                    p_b, stb, _ = cv2.calcOpticalFlowPyrLK(right, img, p_r, None, winSize=LK_WINDOW, maxLevel=LK_LEVELS,
                                                           criteria=LK_CRITERIA)
                    for k, i in enumerate(ids):
                        if not st[k, 0] or not stb[k, 0] or np.linalg.norm(p_b[k, 0] - p_l[k, 0]) > MAX_BACKWARD_PX:
                            continue
                        e0 = np.array(left_pts[k]) - np.array(truth0[k])
                        e1 = p_r[k, 0] - np.array(truth1[k])
                        pairs.append((f - tracks[i]["f0"], e0[0], e0[1], float(e1[0]), float(e1[1])))
        if len(active) < max_cnt:
            mask = np.full(img.shape, 255, np.uint8)
            for (u, v) in active.values():
                cv2.circle(mask, (int(round(u)), int(round(v))), min_dist, 0, -1)
            corners = cv2.goodFeaturesToTrack(img, max_cnt - len(active), 0.01, min_dist, mask=mask)
            for q in (corners.reshape(-1, 2) if corners is not None else []):
                u, v = float(q[0]), float(q[1])
                i = next_id
                next_id += 1
                active[i] = (u, v)
                anchors[i] = (f, (u, v))
                if affine:
                    patches[i] = affine_anchor_patch(img_f, (u, v))
                P_c = smooth_surface_point(depth, u, v, K, D)
                if P_c is None:
                    continue
                tracks[i] = {"P_w": R @ P_c + p, "f0": f, "uv0": (u, v), "obs": [], "occluded": False}
        if anchor:
            images[f] = img
            used = {a[0] for a in anchors.values()}
            images = {k: im for k, im in images.items() if k in used or k == f}
        prev = img
    return tracks, anchor_counts, K


def stereo_matches(seq, frames=0, max_cnt=150, min_dist=30, every=5):
    """Left-to-right KLT as the stereo front end matches (no guess, the whole pyramid both ways,
    0.5 px backward check) on fresh corners of every `every`-th frame, against the true cam1
    projection of each corner's depth. Returns rows (true disparity [px], error u, error v)."""
    cams = [os.path.join(seq, "mav0", f"cam{c}") for c in (0, 1)]
    K0, D0 = read_camera(cams[0])
    K1, D1 = read_camera(cams[1])
    rows0, rows1 = read_depth_rows(cams[0]), read_depth_rows(cams[1])
    if len(rows0) != len(rows1) or any(a[0] != b[0] for a, b in zip(rows0, rows1)):
        raise InputError(f"{cams[1]}/depth/data.csv: its images are not cam0's")
    n = min(len(rows0), frames) if frames else len(rows0)
    out = []
    for f in range(0, n, every):
        (name, R0, p0), (_, R1, p1) = rows0[f], rows1[f]
        left = read_image(os.path.join(cams[0], "data", name), cv2.IMREAD_GRAYSCALE)
        right = read_image(os.path.join(cams[1], "data", name), cv2.IMREAD_GRAYSCALE)
        depth = read_image(os.path.join(cams[0], "depth", "data", name), cv2.IMREAD_UNCHANGED).astype(np.float64) * 1e-3
        corners = cv2.goodFeaturesToTrack(left, max_cnt, 0.01, min_dist)
        if corners is None:
            continue
        pts, truth, disparity = [], [], []
        for q in corners.reshape(-1, 2):
            u, v = float(q[0]), float(q[1])
            P_c0 = smooth_surface_point(depth, u, v, K0, D0)
            if P_c0 is None:
                continue
            P_w = R0 @ P_c0 + p0
            P_c1 = R1.T @ (P_w - p1)
            if P_c1[2] < 0.1:
                continue
            pu, pv = project(P_c1, K1, D1)
            if not (0 <= pu < right.shape[1] and 0 <= pv < right.shape[0]):
                continue
            pts.append((u, v))
            truth.append((pu, pv))
            disparity.append(u - pu)
        if not pts:
            continue
        p_l = np.array(pts, np.float32).reshape(-1, 1, 2)
        p_r, st, _ = cv2.calcOpticalFlowPyrLK(left, right, p_l, None, winSize=LK_WINDOW, maxLevel=LK_LEVELS,
                                              criteria=LK_CRITERIA)
        p_b, stb, _ = cv2.calcOpticalFlowPyrLK(right, left, p_r, None, winSize=LK_WINDOW, maxLevel=LK_LEVELS,
                                               criteria=LK_CRITERIA)
        for k in range(len(pts)):
            if not st[k, 0] or not stb[k, 0] or np.linalg.norm(p_b[k, 0] - p_l[k, 0]) > MAX_BACKWARD_PX:
                continue
            e = p_r[k, 0] - np.array(truth[k])
            out.append((disparity[k], float(e[0]), float(e[1])))
    return out


def stereo_statistics(rows):
    if not rows:
        return None
    A = np.array(rows)
    n = np.linalg.norm(A[:, 1:], axis=1)
    result = {"n": len(A), "median_px": float(np.median(n)), "p90_px": float(np.percentile(n, 90)),
              "rms_px": float(np.sqrt(np.mean(n * n))), "mean_px": [float(A[:, 1].mean()), float(A[:, 2].mean())],
              "median_u_px": float(np.median(A[:, 1])),
              "share_over_1px": float(np.mean(n > 1.0)), "share_over_3px": float(np.mean(n > 3.0)),
              "by_disparity": []}
    for lo, hi in ((0, 5), (5, 10), (10, 20), (20, 40), (40, 1e9)):
        m = (A[:, 0] >= lo) & (A[:, 0] < hi)
        if m.sum() >= 20:
            result["by_disparity"].append({"disparity_px": [lo, hi if hi < 1e9 else None], "n": int(m.sum()),
                                           "median_abs_u_px": float(np.median(np.abs(A[m, 1]))),
                                           "share_over_1px": float(np.mean(n[m] > 1.0)),
                                           "mean_u_px": float(A[m, 1].mean()), "median_u_px": float(np.median(A[m, 1]))})
    return result


def pair_statistics(pairs):
    """Per age band: the correlation of the cam1 match's error with the cam0 track's (per axis)
    and the slope of cam1's on cam0's (1: the cam1 match carries the cam0 error whole)."""
    if not pairs:
        return None
    A = np.array(pairs)
    out = []
    for lo, hi in ((1, 3), (3, 8), (8, 20), (20, 1000)):
        m = (A[:, 0] >= lo) & (A[:, 0] < hi)
        # the bulk: both errors below 3 px, so a few wrong matches do not decide the figure
        m &= (np.abs(A[:, 1:]) < 3).all(1)
        if m.sum() < 50:
            continue
        row = {"age": [lo, hi if hi < 1000 else None], "n": int(m.sum())}
        for axis, (c0, c1) in (("u", (1, 3)), ("v", (2, 4))):
            x, y = A[m, c0], A[m, c1]
            row[f"corr_{axis}"] = float(np.corrcoef(x, y)[0, 1])
            row[f"slope_{axis}"] = float(np.dot(x - x.mean(), y - y.mean()) / np.dot(x - x.mean(), x - x.mean()))
            row[f"rms0_{axis}_px"] = float(np.sqrt(np.mean(x * x)))
            row[f"rms1_{axis}_px"] = float(np.sqrt(np.mean(y * y)))
        out.append(row)
    return out


def statistics(tracks, K):
    by_age, along, across, radial = {}, [], [], []
    centre = np.array([K[0, 2], K[1, 2]])
    observations = 0
    for tr in tracks.values():
        last = np.array(tr["uv0"])
        for (f, u, v, pu, pv, visible) in tr["obs"]:
            if not visible:
                break
            observations += 1
            truth = np.array([pu, pv])
            e = np.array([u, v]) - truth
            by_age.setdefault(f - tr["f0"], []).append(e)
            motion = truth - last
            last = truth
            if np.linalg.norm(motion) > 0.5:
                d = motion / np.linalg.norm(motion)
                along.append(float(e @ d))
                across.append(float(-e[0] * d[1] + e[1] * d[0]))
            r = truth - centre
            if np.linalg.norm(r) > 50:
                radial.append(float(e @ r / np.linalg.norm(r)))
    out = {"tracks": len(tracks), "observations": observations, "by_age": {}}
    for age in AGES:
        if len(by_age.get(age, [])) >= 20:
            E = np.array(by_age[age])
            n = np.linalg.norm(E, axis=1)
            out["by_age"][str(age)] = {"n": len(E), "median_px": float(np.median(n)),
                                       "rms_px": float(np.sqrt(np.mean(n * n))),
                                       "p90_px": float(np.percentile(n, 90)),
                                       "mean_px": [float(x) for x in E.mean(0)]}
    for name, x in (("along_motion", along), ("across_motion", across), ("radial", radial)):
        x = np.array(x)
        out[name] = ({"n": len(x), "mean_px": float(x.mean()), "median_px": float(np.median(x)),
                      "sem_px": float(x.std() / np.sqrt(len(x)))} if len(x) else None)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sequence", help="folder holding mav0/, written by supervins sim --depth")
    ap.add_argument("--frames", type=int, default=0, help="only the first N images (0: all)")
    ap.add_argument("--max-cnt", type=int, default=150)
    ap.add_argument("--min-dist", type=int, default=30)
    ap.add_argument("--anchor", type=int, default=0, help="refine against the anchor image, re-anchoring every N frames")
    ap.add_argument("--affine-anchor", action="store_true",
                    help="align every track with its first patch (affine ECC), as klt_anchor_refine does")
    ap.add_argument("--stereo", action="store_true",
                    help="also score left-to-right matches (cam1 and its depth/data.csv needed), every 5th frame")
    ap.add_argument("--json", help="also write the result here")
    args = ap.parse_args(argv)
    if args.frames < 0 or args.max_cnt < 1 or args.min_dist < 1 or args.anchor < 0:
        ap.error("--frames and --anchor must be >= 0, --max-cnt and --min-dist >= 1")
    if args.anchor and args.affine_anchor:
        ap.error("--anchor and --affine-anchor are two ways of anchoring: give one")
    try:
        pairs = [] if args.stereo else None
        tracks, anchor_counts, K = track_sequence(args.sequence, args.frames, args.max_cnt, args.min_dist, args.anchor,
                                                  pairs, args.affine_anchor)
    except InputError as e:
        print(f"track_accuracy: error: {e}", file=sys.stderr)
        return 1
    out = statistics(tracks, K)
    if args.stereo:
        try:
            out["stereo"] = stereo_statistics(stereo_matches(args.sequence, args.frames, args.max_cnt, args.min_dist))
            out["stereo_of_tracks"] = pair_statistics(pairs)
        except InputError as e:
            print(f"track_accuracy: error: {e}", file=sys.stderr)
            return 1
    if args.anchor:
        out["anchor"] = dict(anchor_counts, frames=args.anchor)
    if args.affine_anchor:
        out["affine_anchor"] = anchor_counts
    text = json.dumps(out, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
