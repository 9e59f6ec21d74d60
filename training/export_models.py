#!/usr/bin/python3
"""Writes the trained weights as the safetensors files the C++ engine loads (models/).

    /usr/bin/python3 training/export_models.py [--superpoint RUN/model.pt] [--lightglue RUN/model.pt]

Tensor names are the official state-dict names (supervins_models); each file is loaded strictly
into the reference model first, so a written file is known to be complete. The metadata records
the architecture and the inference settings the weights were trained and evaluated with.

A SuperPoint trained with batch normalisation in the encoder (round 3, train_superpoint.py
--batchnorm: its model_bn.pt) is folded here into the official architecture (no BN layers, the C++
engine unchanged); the export checks that the folded model equals the BN model in eval mode within
1e-5 (relative) on random images and refuses to write the file otherwise.
"""

import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import batchnorm_encoder, common  # noqa: E402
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
    sp_state = common.load_weights(args.superpoint)
    if batchnorm_encoder.has_batchnorm(sp_state):
        bn_model = batchnorm_encoder.BatchNormSuperPoint(
            sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM))
        bn_model.load_state_dict(sp_state)
        sp.load_state_dict(batchnorm_encoder.fold(sp_state))
        images = torch.rand(2, 1, 120, 160, generator=torch.Generator().manual_seed(0))
        diff = batchnorm_encoder.check_fold(bn_model, sp, images)
        print(f"folded the encoder's batch normalisation into its convs (relative difference {diff:.2g})")
    else:
        sp.load_state_dict(sp_state)  # strict: all names, all shapes
    write(sp.state_dict(), os.path.join(args.out_dir, "superpoint_supervins.safetensors"), {
        "model": "superpoint", "widths": ",".join(map(str, common.SUPERPOINT_WIDTHS)),
        "descriptor_dim": str(common.SUPERPOINT_DESCRIPTOR_DIM), "keypoint_threshold": str(KEYPOINT_THRESHOLD),
        "nms_radius": str(NMS_RADIUS), "source": "SuperVINS-C++ training/ (see models/MODEL_CARD.md)"})

    lg = sm.LightGlue(input_dim=common.SUPERPOINT_DESCRIPTOR_DIM, descriptor_dim=train_lightglue.LIGHTGLUE_DIM,
                      n_layers=train_lightglue.LIGHTGLUE_LAYERS, num_heads=train_lightglue.LIGHTGLUE_HEADS)
    lg.load_state_dict(common.load_weights(args.lightglue))
    write(lg.state_dict(), os.path.join(args.out_dir, "lightglue_supervins.safetensors"), {
        "model": "lightglue", "input_dim": str(common.SUPERPOINT_DESCRIPTOR_DIM),
        "descriptor_dim": str(train_lightglue.LIGHTGLUE_DIM), "n_layers": str(train_lightglue.LIGHTGLUE_LAYERS),
        "num_heads": str(train_lightglue.LIGHTGLUE_HEADS), "features": "superpoint_supervins",
        "source": "SuperVINS-C++ training/ (see models/MODEL_CARD.md)"})
    return 0


if __name__ == "__main__":
    sys.exit(main())
