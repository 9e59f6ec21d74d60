#!/usr/bin/python3
"""Matching on held-out simulator frame pairs against depth-and-pose ground truth, per preset.

    /usr/bin/python3 training/eval_sim_pairs.py [--sequences training/data/sim_eval]
        [--lightglue NAME=FILE.safetensors ...] [--superpoint FILE] [--pairs-per-sequence 40]
        [--max-keypoints 300] [--json OUT.json]

The sequences are training/sim_eval_suite.yaml (trajectories and seeds that neither the matcher's
training suite nor the benchmark suite use), generated with `supervins sim --depth`. On each, a
fixed set of cam0 frame pairs is drawn with VIO's motion statistics (sim_pairs.PairSampler, fixed
seed: 80 % gaps of 1-3 frames at 20 Hz, 20 % up to 2 s, overlap >= 30 %); the same pairs for every
method. The preset is the part of the sequence name after the trajectory (V203_dark_blur ->
dark_blur).

Methods: our SuperPoint (top --max-keypoints, default 300 = the front end's learned_max_keypoints)
with each --lightglue matcher (shipped inference settings: adaptive depth and width, filter 0.1)
and with mutual nearest neighbour; Shi-Tomasi + pyramidal KLT with the backward check (the
classical front end; eval_features' settings, 300 corners, min distance 8 px at 752x480).

Metrics, per preset and over all pairs (and over the pairs more than 3 frames apart, "far"):
* precision: correct matches / matches, a match (i, j) being correct when keypoint i is visible
  in frame B (sim_pairs.project_into) and j lies within 3 px of its true projection; matches from
  keypoints without usable depth (depth edge, no surface) are left out of both counts;
* recall: correct matches / ground-truth matches (sim_pairs.ground_truth_matches: mutual nearest
  within 3 px), capped at 1; KLT: correct tracks / corners visible in B;
* relative pose: essential matrix (RANSAC, 1 px) on the undistorted matches and recoverPose;
  rotation error (deg, median) and the fraction of pairs with both the rotation error and the
  angle between the true and estimated translation directions under 5 deg (pairs with a baseline
  of at least 5 cm; below that the direction is not observable at these depths).
"""

import argparse
import os
import sys
import time

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import eval_features as ev  # noqa: E402
from supervins_training import common, sim_pairs  # noqa: E402

CORRECT_PX = 3.0
POSE_DEG = 5.0
MIN_BASELINE_M = 0.05


def preset_of(name: str) -> str:
    return name.split("_", 1)[1] if "_" in name else name


def undistort(cal: sim_pairs.Calibration, pix: np.ndarray) -> np.ndarray:
    return cv2.undistortPoints(pix.reshape(-1, 1, 2).astype(np.float64), cal.K, cal.dist).reshape(-1, 2)


def pose_errors(cam, a, b, p0, p1):
    """(rotation error deg, translation direction error deg or nan) of the essential-matrix pose."""
    R_true, t_true = sim_pairs._relative(cam, a, cam, b)
    if len(p0) < 8:
        return 180.0, 180.0
    x0, x1 = undistort(cam.calibration, p0), undistort(cam.calibration, p1)
    f = float(cam.calibration.K[0, 0])
    E, inl = cv2.findEssentialMat(x0, x1, np.eye(3), cv2.RANSAC, 0.999, 1.0 / f)
    if E is None or E.shape != (3, 3):
        return 180.0, 180.0
    _, R, t, _ = cv2.recoverPose(E, x0, x1, np.eye(3), mask=inl)
    cos_r = (np.trace(R.T @ R_true) - 1) / 2
    rot = float(np.degrees(np.arccos(np.clip(cos_r, -1, 1))))
    if np.linalg.norm(t_true) < MIN_BASELINE_M:
        return rot, float("nan")
    cos_t = float(t.ravel() @ t_true / (np.linalg.norm(t) * np.linalg.norm(t_true)))
    return rot, float(np.degrees(np.arccos(np.clip(cos_t, -1, 1))))


def score(cam, a, b, k0, k1, matches, gt_count):
    """Precision / recall / pose figures of one pair's matches [K,2] (indices into k0, k1)."""
    p01, st = sim_pairs.project_into(cam, a, cam, b, k0)
    if len(matches):
        i, j = matches[:, 0], matches[:, 1]
        known = st[i] != sim_pairs.UNKNOWN
        err = np.linalg.norm(p01[i] - k1[j], axis=1)
        correct = (st[i] == sim_pairs.VISIBLE) & (err <= CORRECT_PX)
        n_known, n_correct = int(known.sum()), int(correct.sum())
        rot, trans = pose_errors(cam, a, b, k0[i], k1[j])
    else:
        n_known = n_correct = 0
        rot, trans = 180.0, 180.0
    return {"matches": int(len(matches)), "judged": n_known, "correct": n_correct, "gt": int(gt_count),
            "rot_deg": rot, "trans_deg": trans}


def klt_pair(cam, a, b, img0, img1, max_corners):
    k0 = cv2.goodFeaturesToTrack(img0, max_corners, 0.01, 8)
    k0 = np.zeros((0, 2)) if k0 is None else k0.reshape(-1, 2).astype(np.float64)
    tracked, ok = ev.klt(img0, img1, k0)
    p01, st = sim_pairs.project_into(cam, a, cam, b, k0)
    known = ok & (st != sim_pairs.UNKNOWN)
    correct = ok & (st == sim_pairs.VISIBLE) & (np.linalg.norm(p01 - tracked, axis=1) <= CORRECT_PX)
    rot, trans = pose_errors(cam, a, b, k0[ok], tracked[ok]) if ok.sum() >= 8 else (180.0, 180.0)
    return {"matches": int(ok.sum()), "judged": int(known.sum()), "correct": int(correct.sum()),
            "gt": int((st == sim_pairs.VISIBLE).sum()), "rot_deg": rot, "trans_deg": trans}


def summarise(rows):
    if not rows:
        return {}
    judged = np.array([r["judged"] for r in rows], float)
    correct = np.array([r["correct"] for r in rows], float)
    gt = np.array([r["gt"] for r in rows], float)
    prec = np.where(judged > 0, correct / np.maximum(judged, 1), 0.0)
    rec = np.where(gt > 0, np.minimum(1.0, correct / np.maximum(gt, 1)), 0.0)
    rot = np.array([r["rot_deg"] for r in rows])
    trans = np.array([r["trans_deg"] for r in rows])
    has_t = ~np.isnan(trans)
    pose_ok = (rot[has_t] <= POSE_DEG) & (trans[has_t] <= POSE_DEG)
    return {"pairs": len(rows), "precision": float(prec.mean()), "recall": float(rec.mean()),
            "matches": float(np.mean([r["matches"] for r in rows])), "correct": float(correct.mean()),
            "rot_err_median_deg": float(np.median(rot)), "pose_acc_5deg": float(pose_ok.mean()) if has_t.any() else
            float("nan"), "pose_pairs": int(has_t.sum())}


def main() -> int:
    models_dir = os.path.join(common.REPO_DIR, "models")
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sequences", default=os.path.join(common.DATA_DIR, "sim_eval"))
    parser.add_argument("--superpoint", default=os.path.join(models_dir, "superpoint_supervins.safetensors"))
    parser.add_argument("--lightglue", action="append", default=[],
                        help="NAME=FILE.safetensors (repeatable; default: shipped=models/lightglue_supervins...)")
    parser.add_argument("--pairs-per-sequence", type=int, default=40)
    parser.add_argument("--max-keypoints", type=int, default=300)
    parser.add_argument("--no-klt", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--json", default="", help="also write the figures here")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    matchers = {}
    for spec in args.lightglue or [f"shipped={os.path.join(models_dir, 'lightglue_supervins.safetensors')}"]:
        if "=" not in spec:
            parser.error(f"--lightglue {spec}: expected NAME=FILE")
        name, path = spec.split("=", 1)
        if not os.path.isfile(path):
            parser.error(f"--lightglue {spec}: {path} does not exist")
        matchers[name] = path
    try:
        cameras = sim_pairs.load_cameras(args.sequences)
    except sim_pairs.SimDataError as e:
        sys.exit(f"eval_sim_pairs: {e}")
    ev.MAX_KEYPOINTS = args.max_keypoints
    models = {}
    for name, path in matchers.items():
        models[name] = ev.Ours(args.superpoint, path)
        models[name].sp.config.max_keypoints = args.max_keypoints
    first = next(iter(models.values()))
    methods = [f"lightglue:{n}" for n in matchers] + ["mnn"] + ([] if args.no_klt else ["klt"])
    rows = {}  # (preset, method) -> list of per-pair results, with the gap
    t0 = time.time()
    with torch.no_grad():
        for ci, cam in enumerate(cameras):
            sampler = sim_pairs.PairSampler([cam])
            rng = np.random.default_rng([args.seed, ci])
            preset = preset_of(cam.sequence)
            for _ in range(args.pairs_per_sequence):
                _, a, b = sampler.sample(rng)
                img0, img1 = cam.image(a), cam.image(b)
                f0, f1 = first.features(img0), first.features(img1)
                k0, k1 = f0[0].astype(np.float64), f1[0].astype(np.float64)
                m0, _ = sim_pairs.ground_truth_matches(cam, a, b, torch.from_numpy(f0[0]), torch.from_numpy(f1[0]))
                gt_count = int((m0 >= 0).sum())
                w, h = cam.calibration.width, cam.calibration.height
                for method in methods:
                    if method.startswith("lightglue:"):
                        m = models[method.split(":", 1)[1]].match_lightglue(f0, f1, w, h)
                        r = score(cam, a, b, k0, k1, m, gt_count)
                    elif method == "mnn":
                        r = score(cam, a, b, k0, k1, ev.mutual_nn(f0[1], f1[1]), gt_count)
                    else:
                        r = klt_pair(cam, a, b, img0, img1, args.max_keypoints)
                    r["gap"] = abs(b - a)
                    r["sequence"] = cam.sequence
                    rows.setdefault((preset, method), []).append(r)
            print(f"{cam.sequence}: {args.pairs_per_sequence} pairs ({time.time() - t0:.0f} s)", flush=True)
    presets = sorted({p for p, _ in rows}, key=lambda p: ["normal", "dark", "blur", "dark_blur", "fast"].index(p)
                     if p in ["normal", "dark", "blur", "dark_blur", "fast"] else 99)
    table = {}
    for preset in presets:
        for method in methods:
            rs = rows[(preset, method)]
            table[f"{preset}/{method}"] = {"all": summarise(rs), "far": summarise([r for r in rs if r["gap"] > 3])}
    print(f"\n{len(cameras)} sequences in {args.sequences}, {args.pairs_per_sequence} pairs each, "
          f"top-{args.max_keypoints}, correct = within {CORRECT_PX:g} px")
    print("| preset | method | precision | recall | matches | correct | rot. err. median (deg) | pose acc. 5 deg "
          "| far pairs: precision | far: recall | far: pose acc. |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for preset in presets:
        for method in methods:
            s, f = table[f"{preset}/{method}"]["all"], table[f"{preset}/{method}"]["far"]
            print(f"| {preset} | {method} | {s['precision']:.3f} | {s['recall']:.3f} | {s['matches']:.0f} | "
                  f"{s['correct']:.0f} | {s['rot_err_median_deg']:.3f} | "
                  f"{s['pose_acc_5deg']:.2f} ({s['pose_pairs']}) | "
                  f"{f.get('precision', float('nan')):.3f} | {f.get('recall', float('nan')):.3f} | "
                  f"{f.get('pose_acc_5deg', float('nan')):.2f} ({f.get('pairs', 0)}) |")
    if args.json:
        out = {"sequences": [c.sequence for c in cameras], "pairs_per_sequence": args.pairs_per_sequence,
               "max_keypoints": args.max_keypoints, "matchers": matchers, "superpoint": args.superpoint,
               "table": table, "pairs": {f"{p}/{m}": r for (p, m), r in rows.items()}}
        common.write_json_atomically(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
