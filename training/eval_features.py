#!/usr/bin/python3
"""Evaluation of the shipped weights against ORB, Shi-Tomasi + KLT and XFeat + LighterGlue-L3.

    /usr/bin/python3 training/eval_features.py            # writes models/eval_results.json and the
                                                           # metrics section of models/MODEL_CARD.md

Data: textured crops (480x640; supervins_training/photos.py: at least half of the 32x32 blocks
with a mean gradient of 4 DN/px or more) of the held-out photographs (never used in training), each warped by a random homography (EVAL_RANGE below) and degraded four ways, both
views independently (supervins_training/photometric.py CONDITIONS: normal, dark, blur,
dark_blur). Metrics per condition, averaged over the pairs:

* repeatability: share of the keypoints in the common view whose projection has a detection of
  the other view within 3 px (both directions);
* localisation error: mean distance (px) of those repeated keypoints to their counterpart;
* homography accuracy at 1/3/5 px: share of pairs whose estimated homography (OpenCV MAGSAC++,
  3 px, on the method's matches) moves the four image corners on average by at most that far from
  the true homography (a pair without an estimate counts as a failure);
* matching precision: share of the matches whose projection error is at most 3 px;
* matching recall: correct matches / ground-truth correspondences, i.e. mutual nearest keypoints
  within 3 px (for KLT, which tracks instead of detecting in the second view: keypoints of
  view 0 that project inside view 1).

XFeat + LighterGlue-L3 (third party, ../shared/weights) is loaded into the PyTorch reference
models from its ONNX files; that column is skipped with a note when ../shared is absent.
"""

import argparse
import json
import os
import sys
import time

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import common, homographies, photometric, photos  # noqa: E402

EVAL_RANGE = homographies.HomographyRange(max_rotation_deg=15.0, scale_range=(0.8, 1.25), max_translation=0.1,
                                          max_perspective=0.12)
SHARED_WEIGHTS = os.path.join(os.path.dirname(common.REPO_DIR), "shared", "weights", "xfeat_lightglue_onnx")
CORRECT_PX = 3.0
MAX_KEYPOINTS = 1024
METHODS = ["ours_superpoint_lightglue", "ours_superpoint_mnn", "orb", "shi_tomasi_klt", "xfeat_lighterglue_l3"]
LABELS = {
    "ours_superpoint_lightglue": "SuperPoint + LightGlue (ours)",
    "ours_superpoint_mnn": "SuperPoint (ours) + mutual NN",
    "orb": "ORB + Hamming mutual NN (OpenCV)",
    "shi_tomasi_klt": "Shi-Tomasi + pyramidal KLT (OpenCV)",
    "xfeat_lighterglue_l3": "XFeat + LighterGlue-L3 (third party)",
}


def project(points: np.ndarray, H: np.ndarray) -> np.ndarray:
    if len(points) == 0:
        return points.reshape(0, 2)
    return homographies.warp_points(points.astype(np.float64), H)


def inside(p: np.ndarray, w: int, h: int) -> np.ndarray:
    return (p[:, 0] >= 0) & (p[:, 0] <= w - 1) & (p[:, 1] >= 0) & (p[:, 1] <= h - 1)


def nearest(a: np.ndarray, b: np.ndarray):
    """For each row of a, the index of and distance to the nearest row of b."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros(len(a), int), np.full(len(a), np.inf)
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    idx = d.argmin(1)
    return idx, d[np.arange(len(a)), idx]


def detector_metrics(k0, k1, H, w, h):
    """(repeatability, localisation error, ground-truth correspondence count)."""
    Hinv = np.linalg.inv(H)
    p01 = project(k0, H)
    p10 = project(k1, Hinv)
    c0 = inside(p01, w, h)
    c1 = inside(p10, w, h)
    if c0.sum() + c1.sum() == 0:
        return 0.0, np.nan, 0
    _, d0 = nearest(p01[c0], k1)
    _, d1 = nearest(p10[c1], k0)
    rep = ((d0 <= CORRECT_PX).sum() + (d1 <= CORRECT_PX).sum()) / (c0.sum() + c1.sum())
    close = np.concatenate([d0[d0 <= CORRECT_PX], d1[d1 <= CORRECT_PX]])
    loc = float(close.mean()) if len(close) else np.nan
    # Ground-truth correspondences: mutual nearest neighbours within the threshold.
    n01, dd = nearest(p01, k1)
    n10, _ = nearest(p10, k0)
    gt = sum(1 for i in range(len(k0)) if dd[i] <= CORRECT_PX and n10[n01[i]] == i) if len(k1) else 0
    return float(rep), loc, gt


def homography_error(m0, m1, H, w, h):
    if len(m0) < 4:
        return np.inf
    # MAGSAC++ (OpenCV's USAC), not classic RANSAC: with a 3 px threshold RANSAC's final model is
    # fitted to inliers weighted alike, so 1-3 px residuals (coarse pyramid levels, cell-quantised
    # keypoints) tilt it: on a pure 32x64 px translation with ~500 correct ORB matches it gave
    # corner errors of 2.5-8 px, MAGSAC++ 0.2-1.0 px (training/check_evaluation.py). The ruler
    # should measure the correspondences, not the estimator's weakness.
    Hest, _ = cv2.findHomography(m0.astype(np.float64), m1.astype(np.float64), cv2.USAC_MAGSAC, 3.0, maxIters=5000,
                                 confidence=0.999)
    if Hest is None:
        return np.inf
    corners = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1]], np.float64)
    return float(np.linalg.norm(project(corners, Hest) - project(corners, H), axis=1).mean())


class Ours:
    def __init__(self, superpoint_path, lightglue_path):
        meta_sp = sm.safetensors_io.load_metadata(superpoint_path)
        sp_state = {k: torch.from_numpy(v) for k, v in sm.load_file(superpoint_path).items()}
        widths = [sp_state[f"{n}.weight"].shape[0] for n in ("conv1a", "conv2a", "conv3a", "conv4a", "convPa")]
        self.sp = sm.SuperPoint(widths=widths, descriptor_dim=sp_state["convDb.weight"].shape[0],
                                keypoint_threshold=float(meta_sp.get("keypoint_threshold", 0.005)),
                                max_keypoints=MAX_KEYPOINTS)
        self.sp.load_state_dict(sp_state)
        self.sp.eval()
        lg_state = {k: torch.from_numpy(v) for k, v in sm.load_file(lightglue_path).items()}
        meta_lg = sm.safetensors_io.load_metadata(lightglue_path)
        self.lg = sm.LightGlue(input_dim=int(meta_lg["input_dim"]), descriptor_dim=int(meta_lg["descriptor_dim"]),
                               n_layers=int(meta_lg["n_layers"]), num_heads=int(meta_lg["num_heads"]))
        self.lg.load_state_dict(lg_state)
        self.lg.eval()

    def features(self, img):
        out = self.sp(torch.from_numpy(img / 255.0).float()[None, None])
        return out["keypoints"][0].numpy(), out["descriptors"][0]

    def match_lightglue(self, f0, f1, w, h):
        k0, d0 = f0
        k1, d1 = f1
        if len(k0) == 0 or len(k1) == 0:
            return np.zeros((0, 2), int)
        r = self.lg(torch.from_numpy(k0)[None], d0[None], (w, h), torch.from_numpy(k1)[None], d1[None], (w, h))
        return r["matches"].numpy()


def mutual_nn(d0: torch.Tensor, d1: torch.Tensor) -> np.ndarray:
    if len(d0) == 0 or len(d1) == 0:
        return np.zeros((0, 2), int)
    sim = d0 @ d1.T
    a = sim.argmax(1)
    b = sim.argmax(0)
    i = torch.arange(len(d0))
    keep = b[a] == i
    return torch.stack([i[keep], a[keep]], 1).numpy()


class XFeatLighterGlue:
    def __init__(self, weights_dir):
        import onnx
        from onnx_to_safetensors import extract

        x = extract(onnx.load(os.path.join(weights_dir, "xfeat_1024_640x360.onnx")))
        self.xfeat = sm.XFeatModel(folded_batchnorm=True)
        self.xfeat.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in x.items()})
        self.xfeat.eval()
        lg = extract(onnx.load(os.path.join(weights_dir, "lighterglue_L3.onnx")))
        # The ONNX file holds the first 3 of LighterGlue's 6 layers and the assignment head of the
        # third; with adaptive depth/width off only that head is used (the others stay unused).
        self.lg = sm.LightGlue(input_dim=64, descriptor_dim=96, n_layers=3, num_heads=1, depth_confidence=-1,
                               width_confidence=-1)
        missing = self.lg.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in lg.items()},
                                          strict=False).missing_keys
        assert all(k.startswith(("log_assignment.0", "log_assignment.1", "token_confidence")) for k in missing), missing
        self.lg.eval()

    def features(self, img):
        out = sm.detect_and_compute(self.xfeat, torch.from_numpy(img / 255.0).float()[None, None], top_k=MAX_KEYPOINTS)
        return out["keypoints"].numpy(), out["descriptors"]

    def match(self, f0, f1, w, h):
        k0, d0 = f0
        k1, d1 = f1
        if len(k0) == 0 or len(k1) == 0:
            return np.zeros((0, 2), int)
        r = self.lg(torch.from_numpy(k0).float()[None], d0[None], (w, h), torch.from_numpy(k1).float()[None], d1[None],
                    (w, h))
        return r["matches"].numpy()


def orb_pair(img0, img1):
    orb = cv2.ORB_create(nfeatures=MAX_KEYPOINTS)
    kp0, d0 = orb.detectAndCompute(img0, None)
    kp1, d1 = orb.detectAndCompute(img1, None)
    k0 = np.array([k.pt for k in kp0], np.float64).reshape(-1, 2)
    k1 = np.array([k.pt for k in kp1], np.float64).reshape(-1, 2)
    if d0 is None or d1 is None:
        return k0, k1, np.zeros((0, 2), int)
    ms = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True).match(d0, d1)
    return k0, k1, np.array([[m.queryIdx, m.trainIdx] for m in ms], int).reshape(-1, 2)


def shi_tomasi(img):
    # VINS-Fusion's front end: max_cnt corners, quality 0.01, min_dist (here 8 px at 640x480).
    p = cv2.goodFeaturesToTrack(img, MAX_KEYPOINTS, 0.01, 8)
    return np.zeros((0, 2)) if p is None else p.reshape(-1, 2).astype(np.float64)


def klt(img0, img1, k0):
    """Pyramidal KLT with VINS-Fusion's backward check (0.5 px). Returns tracked positions and status."""
    if len(k0) == 0:
        return np.zeros((0, 2)), np.zeros(0, bool)
    p0 = k0.astype(np.float32).reshape(-1, 1, 2)
    p1, st, _ = cv2.calcOpticalFlowPyrLK(img0, img1, p0, None, winSize=(21, 21), maxLevel=3)
    pb, stb, _ = cv2.calcOpticalFlowPyrLK(img1, img0, p1, None, winSize=(21, 21), maxLevel=3)
    ok = (st[:, 0] == 1) & (stb[:, 0] == 1) & (np.linalg.norm((pb - p0)[:, 0], axis=1) <= 0.5)
    return p1.reshape(-1, 2).astype(np.float64), ok


def evaluate_pair(method, models, img0, img1, H, w, h, cache):
    if method in ("ours_superpoint_lightglue", "ours_superpoint_mnn"):
        if "ours" not in cache:
            cache["ours"] = (models["ours"].features(img0), models["ours"].features(img1))
        f0, f1 = cache["ours"]
        k0, k1 = f0[0].astype(np.float64), f1[0].astype(np.float64)
        t = time.time()
        m = models["ours"].match_lightglue(f0, f1, w, h) if method == "ours_superpoint_lightglue" else mutual_nn(f0[1], f1[1])
    elif method == "orb":
        k0, k1, m = orb_pair(img0, img1)
    elif method == "xfeat_lighterglue_l3":
        x = models["xfeat"]
        f0, f1 = x.features(img0), x.features(img1)
        k0, k1 = f0[0].astype(np.float64), f1[0].astype(np.float64)
        m = x.match(f0, f1, w, h)
    else:  # shi_tomasi_klt
        k0, k1 = shi_tomasi(img0), shi_tomasi(img1)
        tracked, ok = klt(img0, img1, k0)
        rep, loc, _ = detector_metrics(k0, k1, H, w, h)
        p01 = project(k0, H)
        err = np.linalg.norm(tracked - p01, axis=1)
        correct = int((ok & (err <= CORRECT_PX)).sum())
        n = int(ok.sum())
        gt = int(inside(p01, w, h).sum())
        return {"repeatability": rep, "localisation_px": loc, "precision": correct / n if n else 0.0,
                "recall": correct / gt if gt else 0.0, "matches": n,
                "h_error": homography_error(k0[ok], tracked[ok], H, w, h), "keypoints": len(k0)}
    rep, loc, gt = detector_metrics(k0, k1, H, w, h)
    m0, m1 = k0[m[:, 0]] if len(m) else np.zeros((0, 2)), k1[m[:, 1]] if len(m) else np.zeros((0, 2))
    err = np.linalg.norm(project(m0, H) - m1, axis=1) if len(m) else np.zeros(0)
    correct = int((err <= CORRECT_PX).sum())
    return {"repeatability": rep, "localisation_px": loc, "precision": correct / len(m) if len(m) else 0.0,
            "recall": min(1.0, correct / gt) if gt else 0.0, "matches": int(len(m)),
            "h_error": homography_error(m0, m1, H, w, h), "keypoints": len(k0)}


def make_pairs(pairs_per_photo, height, width, seed):
    _, held = photos.split_photos()
    out = []
    for i, p in enumerate(held):
        rng = np.random.default_rng([seed, 1000 + i])
        for crop in photos.random_crops(photos.load_grey(p), pairs_per_photo, height, width, rng, 0.35, 0.9,
                                        min_texture=photos.MIN_TEXTURED_BLOCKS, max_tries=40):
            H = homographies.sample_homography(rng, width, height, EVAL_RANGE)
            warped = homographies.warp_image(crop.astype(np.float32), H, width, height)
            out.append((os.path.relpath(p, "/usr/share"), crop.astype(np.float32), warped, H))
    return out


def summarise(results):
    table = {}
    for cond, per_method in results.items():
        table[cond] = {}
        for method, rows in per_method.items():
            e = np.array([r["h_error"] for r in rows])
            table[cond][method] = {
                "repeatability": float(np.mean([r["repeatability"] for r in rows])),
                "localisation_px": float(np.nanmean([r["localisation_px"] for r in rows])),
                "h_acc_1px": float((e <= 1).mean()), "h_acc_3px": float((e <= 3).mean()),
                "h_acc_5px": float((e <= 5).mean()),
                "precision": float(np.mean([r["precision"] for r in rows])),
                "recall": float(np.mean([r["recall"] for r in rows])),
                "matches": float(np.mean([r["matches"] for r in rows])),
                "keypoints": float(np.mean([r["keypoints"] for r in rows])),
                "pairs": len(rows),
            }
    return table


def markdown(table, meta):
    lines = [f"Measured by `{meta['command']}` on {meta['machine']} ({meta['date']}): {meta['pairs']} pairs per "
             f"condition ({meta['size']} textured crops of the {meta['photos']} held-out photographs, random homographies: "
             f"rotation <= {EVAL_RANGE.max_rotation_deg:.0f} deg, scale {EVAL_RANGE.scale_range[0]}-"
             f"{EVAL_RANGE.scale_range[1]}, perspective <= {EVAL_RANGE.max_perspective}), at most {MAX_KEYPOINTS} "
             f"keypoints per image. Correct = within {CORRECT_PX:.0f} px.", ""]
    if meta.get("note"):
        lines += [meta["note"], ""]
    lines.append("| condition | method | H acc. 1 px | H acc. 3 px | H acc. 5 px | repeatability | loc. error (px) | "
                 "match precision | match recall | matches | keypoints |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for cond, per_method in table.items():
        for method, s in per_method.items():
            lines.append(f"| {cond} | {LABELS[method]} | {s['h_acc_1px']:.2f} | {s['h_acc_3px']:.2f} | "
                         f"{s['h_acc_5px']:.2f} | {s['repeatability']:.2f} | {s['localisation_px']:.2f} | "
                         f"{s['precision']:.2f} | {s['recall']:.2f} | {s['matches']:.0f} | {s['keypoints']:.0f} |")
    lines += ["", "Targets (homography accuracy at 3 px, degraded conditions):", ""]
    lines.append("| condition | ours | ORB | Shi-Tomasi + KLT | XFeat + LG-L3 | beats ORB | beats KLT | >= 80 % of XFeat |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for cond in ("dark", "blur", "dark_blur"):
        if cond not in table:
            continue
        t = table[cond]
        o = t["ours_superpoint_lightglue"]["h_acc_3px"]
        orb = t["orb"]["h_acc_3px"]
        kl = t["shi_tomasi_klt"]["h_acc_3px"]
        xf = t.get("xfeat_lighterglue_l3", {}).get("h_acc_3px")
        xf_text = "n/a" if xf is None else f"{xf:.2f}"
        xf_ok = "n/a" if xf is None else ("yes" if o >= 0.8 * xf else "**no**")
        lines.append(f"| {cond} | {o:.2f} | {orb:.2f} | {kl:.2f} | {xf_text} | {'yes' if o > orb else '**no**'} | "
                     f"{'yes' if o > kl else '**no**'} | {xf_ok} |")
    return "\n".join(lines) + "\n"


BEGIN, END = "<!-- eval_features.py: begin -->", "<!-- eval_features.py: end -->"


def write_card_section(card_path, text):
    with open(card_path) as f:
        card = f.read()
    if BEGIN not in card or END not in card:
        raise SystemExit(f"{card_path}: markers {BEGIN} / {END} not found")
    a, b = card.index(BEGIN) + len(BEGIN), card.index(END)
    new = card[:a] + "\n" + text + card[b:]
    tmp = card_path + ".tmp"
    with open(tmp, "w") as f:
        f.write(new)
    os.replace(tmp, card_path)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    models_dir = os.path.join(common.REPO_DIR, "models")
    parser.add_argument("--superpoint", default=os.path.join(models_dir, "superpoint_supervins.safetensors"))
    parser.add_argument("--lightglue", default=os.path.join(models_dir, "lightglue_supervins.safetensors"))
    parser.add_argument("--pairs-per-photo", type=int, default=8)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--conditions", default="normal,dark,blur,dark_blur")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results", default=os.path.join(models_dir, "eval_results.json"))
    parser.add_argument("--card", default=os.path.join(models_dir, "MODEL_CARD.md"), help="'' to skip")
    parser.add_argument("--xfeat-dir", default=SHARED_WEIGHTS)
    parser.add_argument("--only-baselines", action="store_true", help="fill the baselines' cache and stop")
    args = parser.parse_args()
    torch.set_num_threads(1)

    models = {"ours": Ours(args.superpoint, args.lightglue)}
    methods = list(METHODS)
    note = ""
    if os.path.exists(os.path.join(args.xfeat_dir, "lighterglue_L3.onnx")):
        models["xfeat"] = XFeatLighterGlue(args.xfeat_dir)
    else:
        methods.remove("xfeat_lighterglue_l3")
        note = f"XFeat + LighterGlue-L3 column skipped: {args.xfeat_dir} is absent."
        print(note)
    pairs = make_pairs(args.pairs_per_photo, args.height, args.width, args.seed)
    # The baselines do not depend on our weights: their per-pair results are cached (exactly
    # reproducible: every random draw is seeded) under training/runs/, keyed by the settings.
    key = (f"{args.pairs_per_photo}_{args.height}x{args.width}_seed{args.seed}_{len(pairs)}_{MAX_KEYPOINTS}_"
           f"{photos.photo_fingerprint(photos.split_photos()[1])}")
    cache_path = os.path.join(common.RUNS_DIR, f"eval_baselines_{key}.json")
    baselines = [m for m in methods if not m.startswith("ours")]
    cached = {}
    if os.path.exists(cache_path):
        with open(cache_path) as f:
            cached = json.load(f)
    results = {}
    t0 = time.time()
    for ci, cond in enumerate(args.conditions.split(",")):
        results[cond] = {m: [] for m in methods}
        todo = [m for m in methods if (m.startswith("ours") and not args.only_baselines) or
                (m in baselines and m not in cached.get(cond, {}))]
        for m in baselines:
            if m in cached.get(cond, {}):
                results[cond][m] = cached[cond][m]
        for pi, (_, img0, img1, H) in enumerate(pairs):
            rng = np.random.default_rng([args.seed, ci, pi])
            d0 = np.clip(photometric.apply_condition(img0, cond, rng), 0, 255).astype(np.uint8)
            d1 = np.clip(photometric.apply_condition(img1, cond, rng), 0, 255).astype(np.uint8)
            cache = {}
            for m in todo:
                results[cond][m].append(evaluate_pair(m, models, d0, d1, H, args.width, args.height, cache))
        for m in baselines:
            cached.setdefault(cond, {})[m] = results[cond][m]
        os.makedirs(common.RUNS_DIR, exist_ok=True)
        with open(cache_path + ".tmp", "w") as f:
            json.dump(cached, f)
        os.replace(cache_path + ".tmp", cache_path)
        print(f"{cond}: {len(pairs)} pairs, {(time.time() - t0) / 60:.1f} min", flush=True)
    if args.only_baselines:
        return 0
    table = summarise(results)
    meta = {"command": "make eval-models" if os.environ.get("SUPERVINS_EVAL_VIA_MAKE") else
            "/usr/bin/python3 training/eval_features.py", "machine": "the 2-core dev machine (CPU, PyTorch fp32)",
            "date": time.strftime("%Y-%m-%d"), "pairs": len(pairs), "size": f"{args.width}x{args.height}",
            "photos": len(photos.split_photos()[1]), "note": note}
    os.makedirs(os.path.dirname(args.results), exist_ok=True)
    tmp = args.results + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"meta": meta, "table": table}, f, indent=1)
    os.replace(tmp, args.results)
    text = markdown(table, meta)
    print(text)
    if args.card:
        write_card_section(args.card, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
