#!/usr/bin/python3
"""Golden output of the shipped weights for the C++ test tests/models (CI never trains).

    /usr/bin/python3 training/make_golden.py

Writes two fixed synthetic frames (our own shape generator, 240x320; the second is the first
seen after a small camera motion, i.e. warped by a fixed homography) as PNG, and the PyTorch
reference's output on them with the shipped weights (models/*.safetensors): SuperPoint keypoints,
scores and the descriptors of the strongest keypoints, and the LightGlue matches between the two
frames. The C++ engine must reproduce them (tests/models/test_shipped_weights.cpp), so that an
accidental change of the weights, of the engine or of its defaults is caught. Run it again, and
commit its output, whenever the shipped weights are retrained on purpose.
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
from supervins_training import common, homographies  # noqa: E402
from supervins_training.synthetic_shapes import ShapesConfig, generate  # noqa: E402

MAX_KEYPOINTS = 200
KEYPOINT_THRESHOLD = 0.005
DESCRIPTORS_KEPT = 16  # full descriptors of the strongest keypoints
# A small, fixed inter-frame motion (a few pixels of shift, ~2 degrees of roll, slight zoom).
MOTION = np.array([[0.998, -0.035, 6.0], [0.035, 0.998, -4.0], [1e-5, -2e-5, 1.0]])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    models_dir = os.path.join(common.REPO_DIR, "models")
    parser.add_argument("--superpoint", default=os.path.join(models_dir, "superpoint_supervins.safetensors"))
    parser.add_argument("--lightglue", default=os.path.join(models_dir, "lightglue_supervins.safetensors"))
    parser.add_argument("--out-dir", default=os.path.join(common.REPO_DIR, "tests", "models", "data"))
    args = parser.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)

    frame0_path = os.path.join(args.out_dir, "golden_frame0.png")
    frame1_path = os.path.join(args.out_dir, "golden_frame1.png")
    if not os.path.exists(frame0_path):  # the frames are fixed once; only the outputs are regenerated
        img, _ = generate(np.random.default_rng(20261213), ShapesConfig(height=240, width=320, min_shapes=10,
                                                                        max_shapes=14))
        cv2.imwrite(frame0_path, img)
        warped = homographies.warp_image(img.astype(np.float32), MOTION, 320, 240, border_value=float(img.mean()))
        cv2.imwrite(frame1_path, np.clip(np.round(warped), 0, 255).astype(np.uint8))
    frames = [cv2.imread(p, cv2.IMREAD_GRAYSCALE) for p in (frame0_path, frame1_path)]

    sp_state = {k: torch.from_numpy(v) for k, v in sm.load_file(args.superpoint).items()}
    widths = [sp_state[f"{n}.weight"].shape[0] for n in ("conv1a", "conv2a", "conv3a", "conv4a", "convPa")]
    sp = sm.SuperPoint(widths=widths, descriptor_dim=sp_state["convDb.weight"].shape[0],
                       keypoint_threshold=KEYPOINT_THRESHOLD, max_keypoints=MAX_KEYPOINTS)
    sp.load_state_dict(sp_state)
    sp.eval()
    meta = sm.safetensors_io.load_metadata(args.lightglue)
    lg = sm.LightGlue(input_dim=int(meta["input_dim"]), descriptor_dim=int(meta["descriptor_dim"]),
                      n_layers=int(meta["n_layers"]), num_heads=int(meta["num_heads"]))
    lg.load_state_dict({k: torch.from_numpy(v) for k, v in sm.load_file(args.lightglue).items()})
    lg.eval()

    out = {"superpoint_weights": os.path.basename(args.superpoint), "lightglue_weights": os.path.basename(args.lightglue),
           "max_keypoints": MAX_KEYPOINTS, "keypoint_threshold": KEYPOINT_THRESHOLD, "frames": []}
    feats = []
    for name, img in zip(("golden_frame0.png", "golden_frame1.png"), frames):
        r = sp(torch.from_numpy(img.astype(np.float32) / 255.0)[None, None])
        k, s, d = r["keypoints"][0], r["scores"][0], r["descriptors"][0]
        feats.append((k, d))
        out["frames"].append({"image": name, "width": img.shape[1], "height": img.shape[0],
                              "keypoints": k.tolist(), "scores": s.tolist(),
                              "descriptors": d[:DESCRIPTORS_KEPT].tolist()})
    (k0, d0), (k1, d1) = feats
    m = lg(k0[None], d0[None], (320, 240), k1[None], d1[None], (320, 240))
    out["lightglue"] = {"filter_threshold": lg.filter_threshold, "depth_confidence": lg.depth_confidence,
                        "width_confidence": lg.width_confidence, "stop_layer": int(m["stop_layer"]),
                        "matches": [[int(a), int(b), float(c)] for (a, b), c in zip(m["matches"].tolist(),
                                                                                   m["scores"].tolist())]}
    # How many matches agree with the known motion (a sanity figure for the reader, not a test).
    p = homographies.warp_points(k0.numpy()[m["matches"][:, 0].numpy()].astype(np.float64), MOTION)
    err = np.linalg.norm(p - k1.numpy()[m["matches"][:, 1].numpy()], axis=1)
    out["lightglue"]["correct_within_3px"] = int((err <= 3).sum())
    path = os.path.join(args.out_dir, "golden_output.json")
    with open(path + ".tmp", "w") as f:
        json.dump(out, f, indent=0)
    os.replace(path + ".tmp", path)
    print(f"wrote {path}: {len(k0)} / {len(k1)} keypoints, {len(m['matches'])} matches "
          f"({out['lightglue']['correct_within_3px']} within 3 px of the true motion), stop layer {m['stop_layer']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
