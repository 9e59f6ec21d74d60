#!/usr/bin/python3
"""Writes parity cases for tests/nn: random weights in the *official* checkpoint layout (.pth),
converted by training/convert_official.py (so the converter is exercised too), inputs, and the
outputs of the PyTorch reference models in training/supervins_models.

    /usr/bin/python3 make_cases.py superpoint OUTDIR [--height H --width W --widths a,b,c,d,e --dim D --max-keypoints K
                                                      --subpixel none|quadratic|corner --subpixel-window N]
    /usr/bin/python3 make_cases.py lightglue OUTDIR [--dim D --input-dim I --heads H --layers L --points M,N ...]

OUTDIR receives weights.pth, weights.safetensors, image.png / inputs.safetensors, expected.safetensors.
"""

import argparse
import os
import subprocess
import sys

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
TRAINING = os.path.normpath(os.path.join(HERE, "..", "..", "..", "training"))
sys.path.insert(0, TRAINING)
import supervins_models as sm  # noqa: E402


def convert(pth, out):
    subprocess.run([sys.executable, os.path.join(TRAINING, "convert_official.py"), pth, out], check=True,
                   stdout=subprocess.DEVNULL)


def smooth_image(rng, h, w):
    """A textured test image: blurred noise plus a few rectangles (corners for the detector)."""
    import cv2
    img = rng.random((h, w)).astype(np.float32)
    img = cv2.GaussianBlur(img, (0, 0), 2.0)
    for _ in range(12):
        x0, y0 = rng.integers(0, w - 8), rng.integers(0, h - 8)
        x1, y1 = x0 + rng.integers(4, max(5, w // 3)), y0 + rng.integers(4, max(5, h // 3))
        img[y0:y1, x0:x1] = rng.random()
    img = (img - img.min()) / (img.max() - img.min() + 1e-9)
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)


def superpoint_case(args):
    import cv2
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    widths = [int(v) for v in args.widths.split(",")]
    model = sm.SuperPoint(widths=widths, descriptor_dim=args.dim, max_keypoints=args.max_keypoints,
                          keypoint_threshold=args.threshold, nms_radius=args.nms_radius,
                          remove_borders=args.remove_borders, subpixel=args.subpixel,
                          subpixel_window=args.subpixel_window).eval()
    # Default init gives nearly flat detector logits; spread them so that NMS and top-k see
    # well-separated scores, as trained weights do.
    with torch.no_grad():
        model.convPb.weight.mul_(args.logit_gain)
    os.makedirs(args.outdir, exist_ok=True)
    pth = os.path.join(args.outdir, "weights.pth")
    torch.save(model.state_dict(), pth)  # exactly the superpoint_v1.pth key layout
    convert(pth, os.path.join(args.outdir, "weights.safetensors"))
    image = smooth_image(rng, args.height, args.width)
    cv2.imwrite(os.path.join(args.outdir, "image.png"), image)
    out = model(torch.from_numpy(image.astype(np.float32) / 255.0)[None, None])
    kp, sc, de = out["keypoints"][0], out["scores"][0], out["descriptors"][0]
    sm.save_file({"keypoints": kp.reshape(-1, 2), "scores": sc, "descriptors": de.reshape(-1, args.dim),
                  "dense_scores": out["dense_scores"][0],
                  "dense_descriptors": out["dense_descriptors"][0].permute(1, 2, 0).contiguous()},
                 os.path.join(args.outdir, "expected.safetensors"))
    print(f"superpoint case: {kp.shape[0]} keypoints")


def lightglue_case(args):
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    model = sm.LightGlue(input_dim=args.input_dim, descriptor_dim=args.dim, n_layers=args.layers,
                         num_heads=args.heads, filter_threshold=args.filter_threshold,
                         depth_confidence=args.depth_confidence, width_confidence=args.width_confidence).eval()
    with torch.no_grad():
        for la in model.log_assignment:  # sharper assignments than the default init gives
            la.final_proj.weight.mul_(args.assignment_gain)
        for tc in model.token_confidence:
            tc.token[0].bias.add_(args.confidence_bias)
    os.makedirs(args.outdir, exist_ok=True)
    # The released superpoint_lightglue.pth uses the old names self_attn.{i}/cross_attn.{i}.
    state = {}
    for k, v in model.state_dict().items():
        for i in range(args.layers):
            k = k.replace(f"transformers.{i}.self_attn.", f"self_attn.{i}.").replace(
                f"transformers.{i}.cross_attn.", f"cross_attn.{i}.")
        state[k] = v
    pth = os.path.join(args.outdir, "weights.pth")
    torch.save(state, pth)
    convert(pth, os.path.join(args.outdir, "weights.safetensors"))
    m, n = (int(v) for v in args.points.split(","))
    w0, h0, w1, h1 = 640.0, 480.0, 512.0, 384.0
    k0 = rng.random((m, 2)) * [w0, h0]
    # Half of the second set are perturbed copies of the first, so that there is something to match.
    shared = min(m, n) // 2
    k1 = rng.random((n, 2)) * [w1, h1]
    k1[:shared] = k0[:shared] * [w1 / w0, h1 / h0] + rng.normal(0, 1.0, (shared, 2))
    d0 = rng.normal(size=(m, args.input_dim))
    d1 = rng.normal(size=(n, args.input_dim))
    d1[:shared] = d0[:shared] + 0.3 * rng.normal(size=(shared, args.input_dim))
    d0 /= np.linalg.norm(d0, axis=1, keepdims=True)
    d1 /= np.linalg.norm(d1, axis=1, keepdims=True)
    t = lambda a: torch.from_numpy(np.asarray(a, dtype=np.float32))  # noqa: E731
    out = model(t(k0)[None], t(d0)[None], (w0, h0), t(k1)[None], t(d1)[None], (w1, h1))
    sm.save_file({"kpts0": t(k0), "kpts1": t(k1), "desc0": t(d0), "desc1": t(d1),
                  "size0": t([w0, h0]), "size1": t([w1, h1])}, os.path.join(args.outdir, "inputs.safetensors"))
    sm.save_file({"matches": out["matches"].reshape(-1, 2).to(torch.int64), "scores": out["scores"],
                  "matches0": out["matches0"], "matching_scores0": out["matching_scores0"],
                  "stop_layer": torch.tensor([out["stop_layer"]], dtype=torch.int64),
                  "log_assignment": out["log_assignment"], "kept0": out["kept0"].to(torch.int64),
                  "kept1": out["kept1"].to(torch.int64)}, os.path.join(args.outdir, "expected.safetensors"))
    print(f"lightglue case: {out['matches'].shape[0]} matches, stopped after layer {out['stop_layer']}, "
          f"kept {out['kept0'].numel()}/{m} and {out['kept1'].numel()}/{n}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("model", choices=["superpoint", "lightglue"])
    parser.add_argument("outdir")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--height", type=int, default=120)
    parser.add_argument("--width", type=int, default=160)
    parser.add_argument("--widths", default="64,64,128,128,256")
    parser.add_argument("--dim", type=int, default=256)
    parser.add_argument("--max-keypoints", type=int, default=-1)
    parser.add_argument("--threshold", type=float, default=0.0005)
    parser.add_argument("--nms-radius", type=int, default=4)
    parser.add_argument("--remove-borders", type=int, default=4)
    parser.add_argument("--subpixel", default="none", choices=["none", "quadratic", "corner"])
    parser.add_argument("--subpixel-window", type=int, default=5)
    parser.add_argument("--logit-gain", type=float, default=20.0)
    parser.add_argument("--input-dim", type=int, default=256)
    parser.add_argument("--heads", type=int, default=4)
    parser.add_argument("--layers", type=int, default=3)
    parser.add_argument("--points", default="300,250")
    parser.add_argument("--filter-threshold", type=float, default=0.1)
    parser.add_argument("--depth-confidence", type=float, default=-1)
    parser.add_argument("--width-confidence", type=float, default=-1)
    parser.add_argument("--assignment-gain", type=float, default=4.0)
    parser.add_argument("--confidence-bias", type=float, default=0.0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    (superpoint_case if args.model == "superpoint" else lightglue_case)(args)


if __name__ == "__main__":
    main()
