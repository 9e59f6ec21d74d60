#!/usr/bin/python3
"""Checks the ruler before trusting the evaluation (training/eval_features.py): a few minutes.

    /usr/bin/python3 training/check_evaluation.py [--superpoint models/superpoint_supervins.safetensors]

1. Keypoint coordinates: on synthetic shapes with exactly known corners (our generator, whose
   labels use the pixel-centre convention of cv2: pixel (x, y) is centred at integer x, y), the
   mean offset (bias) of each detector's keypoints to the nearest labelled corner must be below
   0.25 px in x and y (ours, ORB, Shi-Tomasi; XFeat's is printed); a half-pixel or cell-centre convention slip shows up as a bias of 0.5 px
   or more. The median distance is printed (how well each detector localises corners).
2. Identity homography: a crop matched with itself must give the exact homography: every method's
   homography accuracy at 1 px must be at least 0.9 (MIN_IDENTITY_ACCURACY).
3. Pure translation by a multiple of 32 px (the coarsest grid of the networks, so cell-based
   detectors see the same content in the same cells): at least 0.8 at 1 px for every method
   (MIN_SHIFT_ACCURACY); a translation of (5, 3) px is printed as a diagnostic (cell-based detectors are not
   exactly equivariant to sub-cell shifts; this is where a detector's grid bias shows).

Exits 1 when a check fails.
"""

import argparse
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import eval_features as ev  # noqa: E402
from supervins_training import common, homographies, photos  # noqa: E402
from supervins_training.synthetic_shapes import ShapesConfig, generate  # noqa: E402

MAX_BIAS_PX = 0.25
MIN_IDENTITY_ACCURACY = 0.9
# ORB's pyramid (scale 1.2) quantises keypoints of level k to 1.2^k px, so even an integer shift is
# not reproduced exactly by every method: 0.8 at 1 px still catches any convention slip (a 0.5 px
# offset alone puts a method's corner error near 0.5-1 px on every pair).
MIN_SHIFT_ACCURACY = 0.8


def detectors(models):
    out = {
        "orb": lambda img: np.array([k.pt for k in cv2.ORB_create(ev.MAX_KEYPOINTS).detect(img, None)]).reshape(-1, 2),
        "shi_tomasi": ev.shi_tomasi,
        "ours": lambda img: models["ours"].features(img)[0].astype(np.float64),
    }
    if "xfeat" in models:
        out["xfeat"] = lambda img: models["xfeat"].features(img)[0].astype(np.float64)
    return out


def check_corners(models) -> bool:
    rng = np.random.default_rng(5)
    # 480x640, the evaluation size (XFeat then runs without resizing, as in the evaluation).
    frames = [generate(rng, ShapesConfig(height=480, width=640, min_shapes=12, max_shapes=20)) for _ in range(12)]
    ok = True
    for name, detect in detectors(models).items():
        offsets = []
        for img, corners in frames:
            k = detect(img)
            if len(k) == 0 or len(corners) == 0:
                continue
            d = np.linalg.norm(corners[:, None, :] - k[None, :, :], axis=2)
            j = d.argmin(1)
            near = d[np.arange(len(corners)), j] <= 3.0
            offsets.append(k[j[near]] - corners[near])
        off = np.concatenate(offsets) if offsets else np.zeros((0, 2))
        bias = off.mean(0) if len(off) else np.array([np.nan, np.nan])
        good = len(off) > 20 and bool(np.all(np.abs(bias) < MAX_BIAS_PX))
        if name == "xfeat":
            # Third-party weights: where XFeat fires relative to a geometric corner is its own
            # convention (-0.34, -0.12 px here at 480x640, where it runs without resizing, so no
            # scaling of ours is involved); a constant offset cancels between the two views.
            print(f"corners  {name:11s} {len(off):4d} corners found within 3 px, median distance "
                  f"{np.median(np.linalg.norm(off, axis=1)):.2f} px, bias ({bias[0]:+.2f}, {bias[1]:+.2f}) px  (diagnostic)")
            continue
        ok &= good
        print(f"corners  {name:11s} {len(off):4d} corners found within 3 px, median distance "
              f"{np.median(np.linalg.norm(off, axis=1)) if len(off) else np.nan:.2f} px, bias ({bias[0]:+.2f}, "
              f"{bias[1]:+.2f}) px  {'ok' if good else 'FAIL'}")
    return ok


def check_homographies(models, crops, H, label, required: float) -> bool:
    ok = True
    h, w = crops[0].shape
    for method in ev.METHODS:
        if method == "xfeat_lighterglue_l3" and "xfeat" not in models:
            continue
        errors = []
        for crop in crops:
            img0 = crop.astype(np.uint8)
            img1 = np.clip(np.round(homographies.warp_image(crop.astype(np.float32), H, w, h)), 0, 255).astype(np.uint8)
            errors.append(ev.evaluate_pair(method, models, img0, img1, H, w, h, {})["h_error"])
        acc1 = float((np.array(errors) <= 1).mean())
        good = acc1 >= required
        ok &= good
        print(f"{label:17s} {ev.LABELS[method]:38s} H acc. 1 px {acc1:.2f}, median corner error "
              f"{np.median(errors):.3f} px  {'ok' if good else 'FAIL'}{'' if required > 0 else ' (diagnostic)'}")
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    models_dir = os.path.join(common.REPO_DIR, "models")
    parser.add_argument("--superpoint", default=os.path.join(models_dir, "superpoint_supervins.safetensors"))
    parser.add_argument("--lightglue", default=os.path.join(models_dir, "lightglue_supervins.safetensors"))
    parser.add_argument("--xfeat-dir", default=ev.SHARED_WEIGHTS)
    parser.add_argument("--crops", type=int, default=10)
    args = parser.parse_args()
    models = {"ours": ev.Ours(args.superpoint, args.lightglue)}
    if os.path.exists(os.path.join(args.xfeat_dir, "lighterglue_L3.onnx")):
        models["xfeat"] = ev.XFeatLighterGlue(args.xfeat_dir)
    ok = check_corners(models)
    _, held = photos.split_photos()
    rng = np.random.default_rng(11)
    crops = [photos.random_crops(photos.load_grey(held[i % len(held)]), 1, 480, 640, rng, 0.35, 0.9,
                                 min_texture=photos.MIN_TEXTURED_BLOCKS, max_tries=40)[0] for i in range(args.crops)]
    ok &= check_homographies(models, crops, np.eye(3), "identity", MIN_IDENTITY_ACCURACY)
    ok &= check_homographies(models, crops, np.array([[1, 0, 32], [0, 1, 64], [0, 0, 1]], np.float64),
                             "shift (32, 64) px", MIN_SHIFT_ACCURACY)
    check_homographies(models, crops, np.array([[1, 0, 5], [0, 1, 3], [0, 0, 1]], np.float64), "shift (5, 3) px", 0.0)
    print("evaluation checks:", "passed" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
