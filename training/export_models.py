#!/usr/bin/python3
"""Writes the trained weights as the safetensors files the C++ engine loads (models/).

    /usr/bin/python3 training/export_models.py [--superpoint RUN/model.pt] [--lightglue RUN/model.pt]

Tensor names are the official state-dict names (supervins_models); each file is loaded strictly
into the reference model first, so a written file is known to be complete. The metadata records
the architecture and the inference settings the weights were trained and evaluated with.
"""

import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import common  # noqa: E402
import train_lightglue  # noqa: E402

# Inference settings used by the evaluation and the default config (config/models.yaml).
KEYPOINT_THRESHOLD = 0.005
NMS_RADIUS = 4


def write(state, path, metadata):
    tmp = path + ".tmp"
    sm.save_file({k: v.float().contiguous() for k, v in state.items()}, tmp, metadata=metadata)
    os.replace(tmp, path)
    print(f"wrote {path} ({os.path.getsize(path) / 1e6:.2f} MB)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--superpoint", default=os.path.join(common.RUNS_DIR, "superpoint", "model.pt"))
    parser.add_argument("--lightglue", default=os.path.join(common.RUNS_DIR, "lightglue", "model.pt"))
    parser.add_argument("--out-dir", default=os.path.join(common.REPO_DIR, "models"))
    args = parser.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)

    sp = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)
    sp.load_state_dict(torch.load(args.superpoint, map_location="cpu"))  # strict: all names, all shapes
    write(sp.state_dict(), os.path.join(args.out_dir, "superpoint_supervins.safetensors"), {
        "model": "superpoint", "widths": ",".join(map(str, common.SUPERPOINT_WIDTHS)),
        "descriptor_dim": str(common.SUPERPOINT_DESCRIPTOR_DIM), "keypoint_threshold": str(KEYPOINT_THRESHOLD),
        "nms_radius": str(NMS_RADIUS), "source": "SuperVINS-C++ training/ (see models/MODEL_CARD.md)"})

    lg = sm.LightGlue(input_dim=common.SUPERPOINT_DESCRIPTOR_DIM, descriptor_dim=train_lightglue.LIGHTGLUE_DIM,
                      n_layers=train_lightglue.LIGHTGLUE_LAYERS, num_heads=train_lightglue.LIGHTGLUE_HEADS)
    lg.load_state_dict(torch.load(args.lightglue, map_location="cpu"))
    write(lg.state_dict(), os.path.join(args.out_dir, "lightglue_supervins.safetensors"), {
        "model": "lightglue", "input_dim": str(common.SUPERPOINT_DESCRIPTOR_DIM),
        "descriptor_dim": str(train_lightglue.LIGHTGLUE_DIM), "n_layers": str(train_lightglue.LIGHTGLUE_LAYERS),
        "num_heads": str(train_lightglue.LIGHTGLUE_HEADS), "features": "superpoint_supervins",
        "source": "SuperVINS-C++ training/ (see models/MODEL_CARD.md)"})
    return 0


if __name__ == "__main__":
    sys.exit(main())
