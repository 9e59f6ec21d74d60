#!/usr/bin/python3
"""Checks of the round-3 training-only batch normalisation (supervins_training.batchnorm_encoder).

    /usr/bin/python3 training/test_batchnorm_fold.py

1. Folding: a BatchNormSuperPoint with arbitrary (random, non-identity) BN parameters and running
   statistics, in eval mode, and the official SuperPoint with the BNs folded into its convs give
   the same logits and descriptors within 1e-5 relative to the output's scale (fp32: the fold is
   exact algebra, the rest is rounding, ~1e-7 per layer over 10 layers).
2. Calibration: after calibrate(batch), the BN model reproduces the unnormalised network on that
   batch both in train mode (batch statistics = the calibration statistics) and in eval mode
   (running statistics), within 1e-4 relative (train mode recomputes the variance in another
   order of summation).
Exits non-zero on a failure.
"""
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import batchnorm_encoder as bne, common  # noqa: E402


def new_net(seed):
    torch.manual_seed(seed)
    return sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)


def rel(a, b):
    return float((a - b).abs().max() / a.abs().max().clamp(min=1e-12))


def main() -> int:
    torch.set_num_threads(1)
    images = torch.rand(3, 1, 64, 80)
    failures = []
    # 1. folding with arbitrary BN parameters
    model = bne.BatchNormSuperPoint(new_net(1))
    g = torch.Generator().manual_seed(2)
    with torch.no_grad():
        for name in bne.ENCODER_CONVS:
            bn = getattr(model, bne.BN_PREFIX + name)
            c = bn.num_features
            bn.weight.copy_(torch.rand(c, generator=g) * 2 + 0.2)
            bn.bias.copy_(torch.randn(c, generator=g))
            bn.running_mean.copy_(torch.randn(c, generator=g) * 0.1)
            bn.running_var.copy_(torch.rand(c, generator=g) * 0.05 + 0.01)
    folded = new_net(3)
    folded.load_state_dict(bne.fold(model.state_dict()))
    d = bne.check_fold(model, folded, images, tol=1e-5)
    print(f"fold: relative difference {d:.2e} (tolerance 1e-5)")
    model.eval()
    if rel(model.forward_heads(images)["logits"], new_net(1).forward_heads(images)["logits"]) < 1e-2:
        failures.append("the random BNs do not change the output: the fold check would be vacuous")
    # 2. calibration reproduces the unnormalised network
    net = new_net(4)
    with torch.no_grad():
        ref = net.forward_heads(images)
        model = bne.BatchNormSuperPoint(net)
        model.calibrate(images)
        for mode in ("train", "eval"):
            model.train(mode == "train")
            out = model.forward_heads(images)
            for key in ("logits", "descriptors_raw"):
                r = rel(ref[key], out[key])
                print(f"calibration, {mode} mode, {key}: relative difference {r:.2e} (tolerance 1e-4)")
                if r > 1e-4:
                    failures.append(f"calibration {mode} {key}: {r:.3g}")
    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
