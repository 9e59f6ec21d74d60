#!/usr/bin/python3
"""LightGlue's adaptive depth on consecutive video frames: layers run, matches kept, calibration.

    /usr/bin/python3 training/eval_adaptive_depth.py [--superpoint S.safetensors] [--lightglue L.safetensors]
        [--sequence /work/sim-suite/V101_normal] [--pairs 30] [--json OUT.json]

For `--pairs` pairs of consecutive cam0 frames spread over the sequence (EuRoC layout,
mav0/cam0/data/*.png), SuperPoint top-k features of both frames are matched twice with the
PyTorch reference LightGlue: with the shipped inference settings (adaptive depth and width, the
defaults of config/models.yaml) and at full depth and width. Reported:

* layers run by the adaptive path (mean and histogram);
* matches kept: the fraction of the full-depth matches that the adaptive path returns identically
  (same index pair), and the adaptive path's match count relative to full depth;
* calibration of the token-confidence heads (the exit rule's input): at each layer l < L-1, the
  fraction of tokens whose confidence exceeds the exit threshold of layer l, and how many of those
  are really "stable" (their layer-l prediction, argmax over the assignment row/column including
  the dustbin, equals the final layer's: the official training target). The exit rule stops when
  more than `depth_confidence` (0.95) of the tokens are above the threshold.
"""

import argparse
import glob
import os
import sys

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import eval_features as ev  # noqa: E402
from supervins_models.lightglue import normalize_keypoints  # noqa: E402
from supervins_training import common  # noqa: E402


@torch.no_grad()
def token_calibration(lg, k0, d0, k1, d1, size):
    """Per layer l < L-1: (fraction of tokens above the exit threshold, fraction of those stable,
    fraction stable overall) at full depth and width."""
    size = torch.as_tensor(size, dtype=k0.dtype)[None]
    d0, d1 = lg.input_proj(d0), lg.input_proj(d1)
    e0, e1 = lg.posenc(normalize_keypoints(k0, size)), lg.posenc(normalize_keypoints(k1, size))
    preds, confs = [], []
    for i in range(lg.n_layers):
        d0, d1 = lg.transformers[i](d0, d1, e0, e1)
        la = lg.log_assignment[i](d0, d1)[0][0]
        preds.append((la[:-1, :].argmax(-1), la[:, :-1].argmax(-2)))
        if i < lg.n_layers - 1:
            c0, c1 = lg.token_confidence[i](d0, d1)
            confs.append(torch.cat([c0[0], c1[0]]))
    final = torch.cat(preds[-1])
    out = []
    for i, c in enumerate(confs):
        stable = torch.cat(preds[i]) == final
        above = c > lg.confidence_threshold(i)
        out.append((float(above.float().mean()), float(stable[above].float().mean()) if above.any() else float("nan"),
                    float(stable.float().mean())))
    return out


def main() -> int:
    models_dir = os.path.join(common.REPO_DIR, "models")
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--superpoint", default=os.path.join(models_dir, "superpoint_supervins.safetensors"))
    parser.add_argument("--lightglue", default=os.path.join(models_dir, "lightglue_supervins.safetensors"))
    parser.add_argument("--sequence", default="/work/sim-suite/V101_normal")
    parser.add_argument("--pairs", type=int, default=30)
    parser.add_argument("--max-keypoints", type=int, default=1024)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--json", default="", help="also write the figures here")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    frames = sorted(glob.glob(os.path.join(args.sequence, "mav0", "cam0", "data", "*.png")))
    if len(frames) < 2:
        raise SystemExit(f"{args.sequence}: no mav0/cam0/data/*.png frames")
    ev.MAX_KEYPOINTS = args.max_keypoints
    ours = ev.Ours(args.superpoint, args.lightglue)
    ours.sp.config.max_keypoints = args.max_keypoints
    lg = ours.lg
    starts = np.linspace(0, len(frames) - 2, args.pairs).round().astype(int)
    layers, kept, ratio, calib = [], [], [], []
    for s in starts:
        im0 = cv2.imread(frames[s], cv2.IMREAD_GRAYSCALE)
        im1 = cv2.imread(frames[s + 1], cv2.IMREAD_GRAYSCALE)
        h, w = im0.shape
        (k0, d0), (k1, d1) = ours.features(im0), ours.features(im1)
        k0, k1 = torch.from_numpy(k0)[None], torch.from_numpy(k1)[None]
        d0, d1 = d0[None], d1[None]
        lg.depth_confidence, lg.width_confidence = 0.95, 0.99
        adaptive = lg(k0, d0, (w, h), k1, d1, (w, h))
        lg.depth_confidence, lg.width_confidence = -1, -1
        full = lg(k0, d0, (w, h), k1, d1, (w, h))
        lg.depth_confidence, lg.width_confidence = 0.95, 0.99
        fa = {tuple(m) for m in adaptive["matches"].tolist()}
        ff = {tuple(m) for m in full["matches"].tolist()}
        layers.append(adaptive["stop_layer"])
        kept.append(len(fa & ff) / max(len(ff), 1))
        ratio.append(len(fa) / max(len(ff), 1))
        calib.append(token_calibration(lg, k0, d0, k1, d1, (w, h)))
    hist = {int(l): int(c) for l, c in zip(*np.unique(layers, return_counts=True))}
    cal = np.nanmean(np.array(calib, dtype=np.float64), axis=0)  # [layers-1, 3]
    result = {"sequence": args.sequence, "pairs": len(starts), "max_keypoints": args.max_keypoints,
              "layers_run_mean": float(np.mean(layers)), "layers_run_histogram": hist,
              "full_depth_matches_kept": float(np.mean(kept)), "match_count_ratio": float(np.mean(ratio)),
              "calibration": [{"layer": i + 1, "threshold": lg.confidence_threshold(i), "above_threshold": float(c[0]),
                               "stable_when_above": float(c[1]), "stable": float(c[2])} for i, c in enumerate(cal)]}
    print(f"{args.sequence}: {len(starts)} consecutive pairs, top-{args.max_keypoints}: layers run (adaptive) "
          f"mean {result['layers_run_mean']:.2f} of {lg.n_layers}, histogram {hist}; full-depth matches kept "
          f"{100 * result['full_depth_matches_kept']:.1f} %, adaptive/full match count "
          f"{100 * result['match_count_ratio']:.1f} %")
    for c in result["calibration"]:
        print(f"  layer {c['layer']}: exit threshold {c['threshold']:.3f}, "
              f"tokens above {100 * c['above_threshold']:.1f} % "
              f"(exit needs > 95 %), of which stable {100 * c['stable_when_above']:.1f} %; stable overall "
              f"{100 * c['stable']:.1f} %")
    if args.json:
        common.write_json_atomically(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
