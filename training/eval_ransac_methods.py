#!/usr/bin/python3
"""Plain RANSAC against OpenCV's USAC MAGSAC++ in the matching enhancement (issue 15), with and
without sub-pixel keypoints, on real images warped by known homographies.

    /usr/bin/python3 training/eval_ransac_methods.py [--pairs 40] [--seed 15] [--json out.json]
    make bench-ransac

Pairs: real EuRoC MH_05 cam0 frames (../shared/data/real/euroc_MH05_clip_10s, 752x480) and the
same frame warped by a random homography of VIO-sized motion (homographies.VIO_MOTION: up to 8 deg
of rotation, 0.9-1.12 scale, 12 % translation, 6 % perspective), so every match has an exact
ground truth. SuperPoint + LightGlue are the PyTorch reference models (the C++ engine's twins)
with the shipped weights and `supervins run`'s settings (config/*_superpoint.yaml: the networks
see the image at a long side of 376 px, top 300, threshold and NMS radius from the weights'
metadata, LightGlue filter 0.2); keypoints are mapped back to full-resolution pixels as the
tracker does. A match is correct when the true homography puts its first keypoint within 3 px of
the second.

The learned tracker's RANSAC step (features/homography_ransac.cpp) is cv::findHomography on the
same pixel scale (EuRoC's focal length is 458 px, the virtual one 460), so each method runs
cv2.findHomography directly, at thresholds 1 px (SuperVINS' ransacReprojThreshold) and 3 px (the
shipped configs). Per method and threshold: inlier precision (correct among kept), recall (kept
among correct), the share of pairs whose fitted homography moves the image corners by at most
3 px from the truth (H ok), and the mean time of one call.
"""

import argparse
import glob
import os
import sys
import time

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import common, homographies  # noqa: E402

DEFAULT_FRAMES = os.path.join(common.REPO_DIR, "..", "shared", "data", "real", "euroc_MH05_clip_10s", "mav0", "cam0",
                              "data")
LONG_SIDE = 376
MAX_KEYPOINTS = 300
MATCH_THRESHOLD = 0.2
CORRECT_PX = 3.0
METHODS = (("RANSAC", cv2.RANSAC), ("USAC_MAGSAC", cv2.USAC_MAGSAC))
THRESHOLDS = (1.0, 3.0)
SUBPIXEL = (("none", 5), ("corner", 9))


def networks(sp_path: str, lg_path: str, subpixel: str, window: int):
    state = {k: torch.from_numpy(v) for k, v in sm.load_file(sp_path).items()}
    meta = sm.safetensors_io.load_metadata(sp_path)
    widths = [state[f"{n}.weight"].shape[0] for n in ("conv1a", "conv2a", "conv3a", "conv4a", "convPa")]
    sp = sm.SuperPoint(widths=widths, descriptor_dim=state["convDb.weight"].shape[0],
                       keypoint_threshold=float(meta["keypoint_threshold"]), nms_radius=int(meta["nms_radius"]),
                       max_keypoints=MAX_KEYPOINTS, subpixel=subpixel, subpixel_window=window)
    sp.load_state_dict(state)
    lmeta = sm.safetensors_io.load_metadata(lg_path)
    lg = sm.LightGlue(input_dim=int(lmeta["input_dim"]), descriptor_dim=int(lmeta["descriptor_dim"]),
                      n_layers=int(lmeta["n_layers"]), num_heads=int(lmeta["num_heads"]),
                      filter_threshold=MATCH_THRESHOLD)
    lg.load_state_dict({k: torch.from_numpy(v) for k, v in sm.load_file(lg_path).items()})
    return sp.eval(), lg.eval()


def extract(sp, img: np.ndarray):
    h, w = img.shape
    s = LONG_SIDE / max(h, w)
    size = (int(round(w * s)), int(round(h * s)))
    small = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    r = sp(torch.from_numpy(small.astype(np.float32) / 255.0)[None, None])
    k = r["keypoints"][0]
    full = np.c_[(k[:, 0].numpy() + 0.5) * w / size[0] - 0.5, (k[:, 1].numpy() + 0.5) * h / size[1] - 0.5]
    return k, r["descriptors"][0], size, full


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    models = os.path.join(common.REPO_DIR, "models")
    parser.add_argument("--superpoint", default=os.path.join(models, "superpoint_supervins.safetensors"))
    parser.add_argument("--lightglue", default=os.path.join(models, "lightglue_supervins.safetensors"))
    parser.add_argument("--frames", default=DEFAULT_FRAMES)
    parser.add_argument("--pairs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument("--json")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    files = sorted(glob.glob(os.path.join(args.frames, "*.png")))
    if not files:
        print(f"no frames in {args.frames}", file=sys.stderr)
        return 1
    rng = np.random.default_rng(args.seed)
    picks = np.linspace(0, len(files) - 1, args.pairs).astype(int)
    pairs = []
    for i in picks:
        img = cv2.imread(files[i], cv2.IMREAD_GRAYSCALE)
        h, w = img.shape
        H = homographies.sample_homography(rng, w, h, homographies.VIO_MOTION)
        warped = np.clip(np.round(homographies.warp_image(img.astype(np.float32), H, w, h, float(img.mean()))), 0,
                         255).astype(np.uint8)
        pairs.append((img, warped, H))
    corners = np.array([[0, 0], [752, 0], [752, 480], [0, 480]], np.float64)
    results = []
    for subpixel, window in SUBPIXEL:
        sp, lg = networks(args.superpoint, args.lightglue, subpixel, window)
        stats = {(m, t): {"kept": 0, "kept_correct": 0, "correct": 0, "h_ok": 0, "ms": 0.0} for m, _ in METHODS
                 for t in THRESHOLDS}
        matches_total = correct_total = 0
        for img, warped, H in pairs:
            k0, d0, s0, p0 = extract(sp, img)
            k1, d1, s1, p1 = extract(sp, warped)
            m = lg(k0[None], d0[None], s0, k1[None], d1[None], s1)["matches"].numpy()
            if len(m) < 8:
                continue
            a, b = p0[m[:, 0]], p1[m[:, 1]]
            correct = np.linalg.norm(homographies.warp_points(a, H) - b, axis=1) <= CORRECT_PX
            matches_total += len(m)
            correct_total += int(correct.sum())
            for name, method in METHODS:
                for t in THRESHOLDS:
                    t0 = time.perf_counter()
                    Hf, mask = cv2.findHomography(a.astype(np.float32), b.astype(np.float32), method, t, maxIters=2000,
                                                  confidence=0.995)
                    st = stats[(name, t)]
                    st["ms"] += (time.perf_counter() - t0) * 1e3
                    keep = mask.ravel().astype(bool) if mask is not None else np.zeros(len(m), bool)
                    st["kept"] += int(keep.sum())
                    st["kept_correct"] += int((keep & correct).sum())
                    st["correct"] += int(correct.sum())
                    if Hf is not None:
                        err = np.linalg.norm(homographies.warp_points(corners, Hf) - homographies.warp_points(corners, H),
                                             axis=1).mean()
                        st["h_ok"] += int(err <= 3.0)
        print(f"sub-pixel {subpixel}{'' if subpixel == 'none' else f' {window}x{window}'}: {len(pairs)} pairs, "
              f"{matches_total} matches, {correct_total / max(1, matches_total):.3f} correct within {CORRECT_PX:.0f} px")
        for (name, t), st in stats.items():
            row = {"subpixel": subpixel, "subpixel_window": window, "method": name, "threshold_px": t,
                   "precision": st["kept_correct"] / max(1, st["kept"]),
                   "recall": st["kept_correct"] / max(1, st["correct"]), "h_ok": st["h_ok"] / len(pairs),
                   "ms_per_call": st["ms"] / len(pairs), "match_precision": correct_total / max(1, matches_total)}
            results.append(row)
            print(f"  {name:12s} {t:.0f} px: inlier precision {row['precision']:.3f}, recall {row['recall']:.3f}, "
                  f"H ok {row['h_ok']:.2f}, {row['ms_per_call']:.2f} ms a call", flush=True)
    if args.json:
        common.write_json_atomically(args.json, {"pairs": len(pairs), "seed": args.seed, "results": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
