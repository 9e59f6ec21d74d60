#!/usr/bin/python3
"""Checks of the simulator-pair ground truth (supervins_training.sim_pairs): can it fail? yes.

    /usr/bin/python3 training/test_sim_pairs.py [--supervins build/bin/supervins] [--sequence DIR]
        [--scratch DIR]

1. A hand-made sequence (written here, no simulator needed): a textured wall and a textured
   square in front of it, ray-cast through the radial-tangential camera at known poses, in the
   simulator's file format (images, 16-bit mm depth, poses, sensor.yaml). Checks: the camera
   model's projection equals an independent radtan formula and unprojection inverts it;
   projecting A->B->A returns to the start; points behind the square are labelled occluded,
   exactly where the scene says so; the photometric check (below) passes with the true poses and
   fails with the inverted transform; malformed files are refused with their name.
2. A simulator sequence (normal preset, 2 s of V1_01 from 45 s in, mono; generated with
   --supervins into --scratch, or an existing --sequence written with --depth): the same round trip
   and photometric check on real renders, where nothing in this script knows the scene.

The photometric check: Shi-Tomasi corners of frame A that are visible in B, 11x11 patches of A
around them against B's patches at the ground-truth projection and at the projection shifted by
4 px. Correct ground truth gives a high NCC (the renders are exact; only noise, sub-pixel
resampling and the small rotation of the view between 1-3 frames lower it) and far higher than the
shifted patches (texture decorrelates within a few pixels); wrong geometry gives no such gap.
Thresholds: median NCC >= 0.8 at the projection, >= 0.3 above the shifted patches' median, and the
projection beats the shift on >= 80 % of the points. Measured (printed by each run): with the
ground truth 0.88-0.90 (hand-made, 1 DN noise on smooth texture) and 0.93-0.96 (simulator) /
0.78-0.92 / 99-100 %; with the inverted transform -0.06-0.01 / -0.15-0.04 / 34-62 %.
Exits non-zero on a failure.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from supervins_training import sim_pairs as sp  # noqa: E402

FAILURES = []


def check(ok: bool, what: str) -> None:
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        FAILURES.append(what)


# -- the hand-made sequence ---------------------------------------------------------------------
W, H = 320, 240
K = np.array([[250.0, 0, 161.3], [0, 249.0, 118.7], [0, 0, 1]])
DIST = np.array([-0.28, 0.074, 0.0002, 0.00002])  # EuRoC cam0-like radial-tangential
WALL_Z, SQUARE_Z, SQUARE_HALF = 5.0, 2.5, 0.35  # world planes z = const; the square spans |x|,|y| <= half


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def hand_made_poses(n):
    """Camera looking along world +z, sliding in x and yawing slightly: R_wc, p_wc per frame."""
    return [(rot_y(0.01 * i), np.array([-0.2 + 0.05 * i, 0.01 * i, 0.0])) for i in range(n)]


def textures(rng):
    def tex(n, sigma):
        t = cv2.GaussianBlur(rng.uniform(0, 255, (n, n)).astype(np.float32), (0, 0), sigma)
        t = (t - t.mean()) / t.std() * 45 + 128
        return np.clip(t, 0, 255).astype(np.float32)
    return tex(2048, 2.0), tex(512, 1.5)


def render(R_wc, p_wc, wall_tex, square_tex):
    """Ray-cast every pixel centre: image (uint8) and depth along the optical axis (m)."""
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    pix = np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2)
    xy = cv2.undistortPointsIter(pix, K, DIST, None, None,
                                 (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)).reshape(-1, 2)
    rays = np.concatenate([xy, np.ones((len(xy), 1))], 1) @ R_wc.T  # world direction per unit camera z

    def hit(z_plane):
        t = (z_plane - p_wc[2]) / rays[:, 2]  # = depth along the optical axis (camera z of the ray is 1)
        return t, p_wc[None, :2] + t[:, None] * rays[:, :2]

    t_wall, q_wall = hit(WALL_Z)
    t_sq, q_sq = hit(SQUARE_Z)
    on_square = (t_sq > 0) & (np.abs(q_sq[:, 0]) <= SQUARE_HALF) & (np.abs(q_sq[:, 1]) <= SQUARE_HALF)
    depth = np.where(on_square, t_sq, t_wall)
    # texture coordinates: 200 px per metre on the wall (centred), 600 px per metre on the square
    mw = (q_wall * 200 + 1024).astype(np.float32)
    ms = (q_sq * 600 + 256).astype(np.float32)
    iw = cv2.remap(wall_tex, mw[:, 0].reshape(H, W), mw[:, 1].reshape(H, W), cv2.INTER_LINEAR)
    isq = cv2.remap(square_tex, ms[:, 0].reshape(H, W), ms[:, 1].reshape(H, W), cv2.INTER_LINEAR)
    img = np.where(on_square.reshape(H, W), isq, iw)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8), depth.reshape(H, W), on_square.reshape(H, W)


def rotation_to_quaternion(R):
    w = np.sqrt(max(1e-12, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    return w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)


def write_hand_made(root, n=6, seed=0):
    rng = np.random.default_rng(seed)
    wall_tex, square_tex = textures(rng)
    cam = os.path.join(root, "mav0", "cam0")
    os.makedirs(os.path.join(cam, "data"))
    os.makedirs(os.path.join(cam, "depth", "data"))
    with open(os.path.join(cam, "sensor.yaml"), "w") as f:
        f.write("%%YAML:1.0\nsensor_type: camera\nrate_hz: 20\nresolution: [%d, %d]\ncamera_model: pinhole\n"
                "intrinsics: [%r, %r, %r, %r]\ndistortion_model: radial-tangential\n"
                "distortion_coefficients: [%r, %r, %r, %r]\n" % (W, H, K[0, 0], K[1, 1], K[0, 2], K[1, 2], *DIST))
    img_rows, depth_rows, squares = ["#timestamp [ns],filename"], [
        "#timestamp [ns],filename,p_WC_x [m],p_WC_y [m],p_WC_z [m],q_WC_w,q_WC_x,q_WC_y,q_WC_z"], []
    for i, (R, p) in enumerate(hand_made_poses(n)):
        stamp = 1_000_000_000 + i * 50_000_000
        img, depth, on_square = render(R, p, wall_tex, square_tex)
        noise = rng.normal(0, 1.0, img.shape)  # a little sensor noise, as in the renders
        img = np.clip(img + noise, 0, 255).astype(np.uint8)
        cv2.imwrite(os.path.join(cam, "data", f"{stamp}.png"), img)
        cv2.imwrite(os.path.join(cam, "depth", "data", f"{stamp}.png"), np.rint(depth * 1000).astype(np.uint16))
        img_rows.append(f"{stamp},{stamp}.png")
        q = rotation_to_quaternion(R)
        depth_rows.append(f"{stamp},{stamp}.png,{p[0]!r},{p[1]!r},{p[2]!r},{q[0]!r},{q[1]!r},{q[2]!r},{q[3]!r}")
        squares.append(on_square)
    with open(os.path.join(cam, "data.csv"), "w") as f:
        f.write("\n".join(img_rows) + "\n")
    with open(os.path.join(cam, "depth", "data.csv"), "w") as f:
        f.write("\n".join(depth_rows) + "\n")
    return squares


# -- checks -------------------------------------------------------------------------------------
def radtan_formula(K_, dist, pts):
    """Independent radial-tangential projection (Bouguet / OpenCV model with k1 k2 p1 p2)."""
    x, y = pts[:, 0] / pts[:, 2], pts[:, 1] / pts[:, 2]
    k1, k2, p1, p2 = dist
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.stack([K_[0, 0] * xd + K_[0, 2], K_[1, 1] * yd + K_[1, 2]], 1)


def check_camera_model(cal: sp.Calibration, name: str) -> None:
    rng = np.random.default_rng(1)
    pix = np.stack([rng.uniform(0, cal.width - 1, 500), rng.uniform(0, cal.height - 1, 500)], 1)
    z = rng.uniform(0.5, 20, 500)
    pts = cal.unproject(pix, z)
    check(np.allclose(pts[:, 2], z), f"{name}: unproject keeps the depth along the optical axis")
    back = cal.project(pts)
    err = np.abs(back - pix).max()
    check(err < 1e-3, f"{name}: project(unproject(pixel)) = pixel (max error {err:.2e} px, tolerance 1e-3: the "
                      "iterative undistortion converges to ~1e-6)")
    ref = radtan_formula(cal.K, cal.dist, pts)
    err = np.abs(ref - back).max()
    check(err < 1e-6, f"{name}: projection = the radtan formula written here (max {err:.2e} px)")


def patch_ncc(img_a, pa, img_b, pb, r=5):
    size = (2 * r + 1, 2 * r + 1)
    out = np.empty(len(pa))
    fa, fb = img_a.astype(np.float32), img_b.astype(np.float32)
    for i, (x, y) in enumerate(pa):
        a = cv2.getRectSubPix(fa, size, (float(x), float(y))).ravel()
        b = cv2.getRectSubPix(fb, size, (float(pb[i, 0]), float(pb[i, 1]))).ravel()
        a, b = a - a.mean(), b - b.mean()
        out[i] = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-6))
    return out


def photometric_check(cam, a, b, transform=None):
    """(passes, median NCC at the projection, gap to the shifted patches, fraction beating them, n)."""
    img_a, img_b = cam.image(a), cam.image(b)
    corners = cv2.goodFeaturesToTrack(img_a, 300, 0.01, 8, blockSize=5)
    pa = corners.reshape(-1, 2).astype(np.float64)
    margin = 8
    pb, status = sp.project_into(cam, a, cam, b, pa, transform)
    keep = (status == sp.VISIBLE) & (pb[:, 0] >= margin) & (pb[:, 0] <= img_b.shape[1] - 1 - margin) & \
        (pb[:, 1] >= margin) & (pb[:, 1] <= img_b.shape[0] - 1 - margin) & \
        (pa[:, 0] >= margin) & (pa[:, 0] <= img_a.shape[1] - 1 - margin) & (pa[:, 1] >= margin) & \
        (pa[:, 1] <= img_a.shape[0] - 1 - margin)
    pa, pb = pa[keep], pb[keep]
    if len(pa) < 20:
        return False, float("nan"), float("nan"), float("nan"), len(pa)
    rng = np.random.default_rng(2)
    angle = rng.uniform(0, 2 * np.pi, len(pa))
    shifted = pb + 4.0 * np.stack([np.cos(angle), np.sin(angle)], 1)
    true_ncc = patch_ncc(img_a, pa, img_b, pb)
    shift_ncc = patch_ncc(img_a, pa, img_b, shifted)
    med = float(np.median(true_ncc))
    gap = med - float(np.median(shift_ncc))
    beats = float(np.mean(true_ncc > shift_ncc))
    return (med >= 0.8 and gap >= 0.3 and beats >= 0.8), med, gap, beats, len(pa)


def round_trip(cam, a, b):
    """A grid of a's pixels visible in b, projected back with b's depth: pixel error (median, 95 %)."""
    cal = cam.calibration
    u, v = np.meshgrid(np.arange(10, cal.width - 10, 16), np.arange(10, cal.height - 10, 16))
    pa = np.stack([u.ravel(), v.ravel()], 1).astype(np.float64)
    pb, st = sp.project_into(cam, a, cam, b, pa)
    ok = st == sp.VISIBLE
    back, st2 = sp.project_into(cam, b, cam, a, pb[ok])
    ok2 = st2 == sp.VISIBLE
    err = np.linalg.norm(back[ok2] - pa[ok][ok2], axis=1)
    return float(np.median(err)), float(np.percentile(err, 95)), int(ok2.sum())


def inverted(cam, a, b):
    R = cam.R_wc[b].T @ cam.R_wc[a]
    t = cam.R_wc[b].T @ (cam.p_wc[a] - cam.p_wc[b])
    return R.T, -R.T @ t  # T_a_b used as if it were T_b_a


def check_sequence(cam, name, pairs, wrong_pairs):
    for a, b in pairs:
        med, p95, n = round_trip(cam, a, b)
        # nearest-pixel depth on the way back: a 0.5 px offset on a surface changes the depth by
        # <~1 %, which moves the point by well under a pixel at these baselines
        check(n > 50 and med < 0.3 and p95 < 1.0,
              f"{name} {a}->{b}: A->B->A round trip median {med:.3f} px, 95 % {p95:.3f} px over {n} points "
              "(tolerance 0.3 / 1.0 px)")
        ok, med, gap, beats, n = photometric_check(cam, a, b)
        check(ok, f"{name} {a}->{b}: ground truth photometric NCC median {med:.3f}, gap to 4 px shifts {gap:.3f}, "
                  f"beats them on {100 * beats:.0f} % of {n} corners")
    for a, b in wrong_pairs:
        ok, med, gap, beats, n = photometric_check(cam, a, b, inverted(cam, a, b))
        check(not ok, f"{name} {a}->{b}: inverted transform fails the photometric check (NCC median {med:.3f}, "
                      f"gap {gap:.3f}, beats {100 * beats:.0f} % of {n})")


def check_labels(cam, a, b, name):
    """Labels of two Shi-Tomasi sets: matched pairs agree photometrically; sets are consistent."""
    corners = [cv2.goodFeaturesToTrack(cam.image(i), 300, 0.01, 6, blockSize=5).reshape(-1, 2) for i in (a, b)]
    k0, k1 = (torch.from_numpy(c).float() for c in corners)
    m0, m1 = sp.ground_truth_matches(cam, a, b, k0, k1)
    idx = torch.nonzero(m0 >= 0).ravel()
    consistent = bool(torch.all(m1[m0[idx]] == idx))
    check(len(idx) > 20 and consistent, f"{name} {a}->{b}: {len(idx)} mutual ground-truth matches of "
                                        f"{len(k0)}/{len(k1)} corners, matches0 and matches1 agree")
    if len(idx):
        # against the nearest other keypoint of B beyond 5 px of the true projection (a near miss)
        pb, _ = sp.project_into(cam, a, cam, b, k0[idx].numpy().astype(np.float64))
        d = np.linalg.norm(pb[:, None, :] - k1.numpy()[None], axis=2)
        d[d <= 5.0] = np.inf
        ncc = patch_ncc(cam.image(a), k0[idx].numpy(), cam.image(b), k1[m0[idx]].numpy())
        wrong = patch_ncc(cam.image(a), k0[idx].numpy(), cam.image(b), k1[d.argmin(1)].numpy())
        med, gap = float(np.median(ncc)), float(np.median(ncc) - np.median(wrong))
        # two detections of one corner are within 3 px, not exact, so the NCC is lower than at the
        # exact projection: >= 0.6, and >= 0.3 above the near misses
        check(med >= 0.6 and gap >= 0.3, f"{name} {a}->{b}: matched corners' NCC median {med:.3f}, "
                                         f"{gap:.3f} above the nearest other corner beyond 5 px")
    return m0, m1


def check_refusals(root):
    cam = os.path.join(root, "mav0", "cam0")

    def refused(what, expect):
        try:
            sp.load_camera(root)
        except sp.SimDataError as e:
            check(expect in str(e), f"refuses {what}: {e}")
            return
        check(False, f"refuses {what}: it was accepted")

    csv_path = os.path.join(cam, "depth", "data.csv")
    good = open(csv_path).read()
    lines = good.splitlines()
    open(csv_path, "w").write("\n".join(lines[:2] + [lines[2].rsplit(",", 1)[0]] + lines[3:]) + "\n")
    refused("a pose row with a missing field", "data.csv:3")
    fields = lines[2].split(",")
    fields[5] = "2.0"
    open(csv_path, "w").write("\n".join(lines[:2] + [",".join(fields)] + lines[3:]) + "\n")
    refused("a quaternion that is not unit", "data.csv:3")
    open(csv_path, "w").write(good)
    depth_file = os.path.join(cam, "depth", "data", lines[1].split(",")[1])
    os.rename(depth_file, depth_file + ".moved")
    refused("a missing depth image", depth_file)
    os.rename(depth_file + ".moved", depth_file)
    shutil.move(csv_path, csv_path + ".moved")
    refused("a sequence without depth", "--depth")
    shutil.move(csv_path + ".moved", csv_path)
    c = sp.load_camera(root)
    cv2.imwrite(c.depths[0], np.zeros((10, 10), np.uint8))
    try:
        c.depth(0)
        check(False, "refuses an 8-bit depth image: it was accepted")
    except sp.SimDataError as e:
        check(c.depths[0] in str(e), f"refuses an 8-bit depth image: {e}")


def hand_made_checks(scratch):
    root = os.path.join(scratch, "hand_made")
    squares = write_hand_made(root)
    cam = sp.load_camera(root)
    check(len(cam) == 6 and cam.calibration.width == W, "hand-made sequence loads (6 frames, 320x240)")
    check_camera_model(cam.calibration, "hand-made camera")
    check_sequence(cam, "hand-made", [(0, 1), (0, 3), (4, 1)], [(0, 3), (5, 2)])
    # Occlusion from the scene itself: wall points of frame 0 that frame 5 sees on the square.
    pa = np.stack(np.meshgrid(np.arange(4, W - 4, 2), np.arange(4, H - 4, 2)), -1).reshape(-1, 2).astype(float)
    R0, p0 = hand_made_poses(6)[0]
    R5, p5 = hand_made_poses(6)[5]
    on_sq0 = squares[0][pa[:, 1].astype(int), pa[:, 0].astype(int)]
    pb, st = sp.project_into(cam, 0, cam, 5, pa)
    # independent: the wall point's world position, then whether the segment to camera 5 crosses the square
    ray = cv2.undistortPointsIter(pa.reshape(-1, 1, 2), K, DIST, None, None,
                                  (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)).reshape(-1, 2)
    d = np.concatenate([ray, np.ones((len(ray), 1))], 1) @ R0.T
    wall = p0 + d * ((WALL_Z - p0[2]) / d[:, 2])[:, None]
    s = (SQUARE_Z - p5[2]) / (wall[:, 2] - p5[2])
    cross = p5[:2] + s[:, None] * (wall[:, :2] - p5[:2])
    hidden = (np.abs(cross) <= SQUARE_HALF).all(1)
    in_view = (pb[:, 0] >= 0) & (pb[:, 0] <= W - 1) & (pb[:, 1] >= 0) & (pb[:, 1] <= H - 1)
    # away from the square's outline (depth edges are labelled unknown, by design)
    clear = np.abs(np.abs(cross) - SQUARE_HALF).min(1) > 0.03
    sel = ~on_sq0 & clear & in_view & (st != sp.UNKNOWN)
    agree = np.mean((st[sel] == sp.OCCLUDED) == hidden[sel])
    check(hidden[sel].sum() > 20 and agree == 1.0,
          f"hand-made 0->5: occluded exactly where the square hides the wall ({hidden[sel].sum()} hidden of "
          f"{sel.sum()} wall points, agreement {100 * agree:.1f} %)")
    check_labels(cam, 0, 2, "hand-made")
    check_refusals(root)


def sim_checks(seq):
    cam = sp.load_camera(seq)
    check(len(cam) >= 30, f"{seq}: {len(cam)} frames with depth and poses")
    check_camera_model(cam.calibration, "simulator cam0")
    n = len(cam)
    pairs = [(5, 6), (10, 12), (n // 2, n // 2 + 3), (n - 4, n - 7)]
    check_sequence(cam, "sim", pairs, [(10, 12), (n // 2, n // 2 + 3)])
    check_labels(cam, 5, 7, "sim")
    sampler = sp.PairSampler([cam])
    rng = np.random.default_rng(0)
    gaps = [abs(b - a) for _, a, b in (sampler.sample(rng) for _ in range(50))]
    check(np.mean(np.array(gaps) <= 3) >= 0.6, f"sim: sampled pairs mostly gaps 1-3 ({np.bincount(gaps)})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--supervins", default="", help="the supervins binary: generate a 2 s normal sequence")
    parser.add_argument("--sequence", default="", help="an existing simulator sequence written with --depth")
    parser.add_argument("--scratch", default="", help="work folder (default: a temporary one, removed)")
    args = parser.parse_args()
    scratch = args.scratch or tempfile.mkdtemp(prefix="test_sim_pairs_")
    os.makedirs(scratch, exist_ok=True)
    try:
        hand_made_checks(scratch)
        seq = args.sequence
        if not seq and args.supervins:
            seq = os.path.join(scratch, "sim_normal")
            config = os.path.join(scratch, "sim_normal.yaml")
            with open(config, "w") as f:  # 45 s into V1_01, where the camera moves (it starts still), mono
                f.write('preset: normal\nseed: 11\nduration_s: 2\nrig: {stereo: false}\n'
                        'motion: {trajectory: "euroc:V1_01_easy_original.txt", start_offset_s: 45}\n')
            cmd = [args.supervins, "sim", "--config", config, "--depth", "--out", seq, "--overwrite"]
            r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            check(r.returncode == 0, "simulator: " + " ".join(cmd) + ("" if r.returncode == 0 else "\n" + r.stdout))
        if seq and not FAILURES:
            sim_checks(seq)
        elif not seq:
            print("note: no --supervins or --sequence: the simulator checks did not run")
    finally:
        if not args.scratch:
            shutil.rmtree(scratch, ignore_errors=True)
    print(f"{len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
