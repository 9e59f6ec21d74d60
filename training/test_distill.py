#!/usr/bin/python3
"""Checks of the round-5 distillation (supervins_training.distill) and the hard augmentations.

    /usr/bin/python3 training/test_distill.py [--teacher PATH]

1. Detector KL: a student whose logits are the log of the teacher's target gives ~0 (< 1e-5);
   perturbed logits give a clearly larger loss (> 0.05); masked cells do not count.
2. Relational descriptor loss: a 128-d student whose descriptors are the teacher's 64-d ones
   padded with zeros (the same cosine similarities) gives ~0; a rotated copy (any orthogonal map
   of the teacher's space, here padded and rotated in 128-d) also gives ~0 (the loss sees the
   similarity structure, not the coordinates); noisy descriptors give a larger loss.
3. The teacher (when its ONNX file is present: ../shared/weights/xfeat_lightglue_onnx): loads,
   its target sums to 1 in every cell with the cell grid of the image, and the KL of our
   shipped SuperPoint to it is finite and positive. If the file is present but python3-onnx is
   missing or the conversion fails, the test FAILS (it does not skip). Absent file: skipped,
   said so.
4. The trainer end to end: 3 steps (--stop-after) of a 4-step schedule of train_superpoint.py with
   --teacher and --hard-augment on 2 tiny crops; the saved model.pt has exactly the official SuperPoint's tensor names and shapes
   (no teacher weights, nothing training-only), and its log records the distillation losses.
5. Hard augmentations: hard=False never draws a shadow or flicker; the shadow mask lies in
   [1 - strength, 1] and darkens some pixels; flicker bands have the requested depth; an exposure
   step scales the light and nothing else.
Exits non-zero on a failure.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np
import torch
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import supervins_models as sm  # noqa: E402
from supervins_training import common, distill, photometric  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--teacher", default=distill.DEFAULT_TEACHER)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    failures = []

    def check(ok, text):
        print(("ok   " if ok else "FAIL ") + text)
        if not ok:
            failures.append(text)

    # 1. detector KL
    t = F.softmax(torch.randn(2, 65, 6, 8) * 3, 1)
    same = distill.detector_kl(torch.log(t), t)
    pert = distill.detector_kl(torch.log(t) + torch.randn_like(t), t)
    check(abs(float(same)) < 1e-5, f"detector KL of the teacher itself {float(same):.2e} < 1e-5")
    check(float(pert) > 0.05, f"detector KL of perturbed logits {float(pert):.3f} > 0.05")
    mask = torch.zeros(2, 6, 8, dtype=torch.bool)
    mask[:, :3] = True
    logits = torch.log(t).clone()
    logits[:, :, 3:] += 5 * torch.randn_like(logits[:, :, 3:])  # wrong only outside the mask
    masked = distill.detector_kl(logits, t, mask)
    check(abs(float(masked)) < 1e-5, f"detector KL ignores masked cells ({float(masked):.2e})")

    # 2. relational descriptor loss
    t0 = F.normalize(torch.randn(2, 64, 6, 8), dim=1)
    t1 = F.normalize(t0 + 0.3 * torch.randn_like(t0), dim=1)
    pad = lambda x: torch.cat([x, torch.zeros_like(x)], 1)  # noqa: E731
    q, _ = torch.linalg.qr(torch.randn(128, 128))
    rot = lambda x: torch.einsum("ed,bdhw->behw", q, pad(x))  # noqa: E731
    same = distill.descriptor_relational(pad(t0), pad(t1), t0, t1)
    rotated = distill.descriptor_relational(rot(t0), rot(t1), t0, t1)
    s0 = F.normalize(pad(t0) + 0.5 * torch.randn(2, 128, 6, 8), dim=1)
    s1 = F.normalize(pad(t1) + 0.5 * torch.randn(2, 128, 6, 8), dim=1)
    noisy = distill.descriptor_relational(s0, s1, t0, t1)
    check(abs(float(same)) < 1e-5, f"relational loss of the padded teacher {float(same):.2e} < 1e-5")
    check(abs(float(rotated)) < 1e-4, f"relational loss of a rotated teacher {float(rotated):.2e} < 1e-4")
    check(float(noisy) > 0.1, f"relational loss of noisy descriptors {float(noisy):.3f} > 0.1")

    # 3. the teacher
    have_teacher = os.path.exists(args.teacher)
    if have_teacher:
        try:
            teacher = distill.load_xfeat_teacher(args.teacher)
        except BaseException as e:  # SystemExit from a missing python3-onnx included: a failure here
            check(False, f"teacher {args.teacher} present but does not load: {e}")
            teacher = None
        if teacher is not None:
            img = torch.rand(2, 1, 64, 96)
            target = distill.teacher_targets(teacher, img)
            check(tuple(target["prob"].shape) == (2, 65, 8, 12), f"teacher target shape {tuple(target['prob'].shape)}")
            err = float((target["prob"].sum(1) - 1).abs().max())
            check(err < 1e-5 and float(target["prob"].min()) >= 0, f"teacher target is a distribution (|sum-1| {err:.1e})")
            student = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)
            student.load_state_dict(common.load_weights(os.path.join(common.REPO_DIR, "models",
                                                                     "superpoint_supervins.safetensors")))
            kl = float(distill.detector_kl(student.forward_heads(img)["logits"], target["prob"]))
            check(np.isfinite(kl) and kl > 0, f"shipped SuperPoint's KL to the teacher {kl:.3f} finite and > 0")
    else:
        print(f"skip teacher checks: {args.teacher} absent")

    # 4. the trainer end to end (needs the teacher)
    if have_teacher and not failures:
        with tempfile.TemporaryDirectory() as tmp:
            rng = np.random.default_rng(1)
            images = (rng.uniform(0, 255, (2, 64, 96)) * 0 + 128 + 60 * np.sin(
                np.arange(96)[None, None] / 3.0 + np.arange(64)[None, :, None] / 5.0)).astype(np.uint8)
            kp = np.zeros(images.shape, bool)
            kp[:, 16::16, 16::16] = True
            np.savez(os.path.join(tmp, "labels.npz"), images=images, keypoints=kp)
            run = os.path.join(tmp, "run")
            cmd = [sys.executable, os.path.join(HERE, "train_superpoint.py"), "--labels", os.path.join(tmp, "labels.npz"),
                   "--init", os.path.join(common.REPO_DIR, "models", "superpoint_supervins.safetensors"),
                   "--init-descriptor", "--run-dir", run, "--steps", "4", "--stop-after", "3", "--batch", "2", "--batchnorm",
                   "--hard-augment", "--teacher", args.teacher, "--threads", "1", "--no-bf16"]
            r = subprocess.run(cmd, capture_output=True, text=True)
            check(r.returncode == 0, f"train_superpoint.py --teacher runs (rc {r.returncode}) {r.stderr[-400:]}")
            if r.returncode == 0:
                state = torch.load(os.path.join(run, "model.pt"), map_location="cpu")
                ref = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS,
                                    descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM).state_dict()
                same_keys = set(state) == set(ref) and all(state[k].shape == ref[k].shape for k in ref)
                check(same_keys, f"exported model.pt has the official tensors only ({len(state)} of {len(ref)})")
                log = open(os.path.join(run, "log.txt")).read()
                check("kd_det" in log and "kd_desc" in log, "the log records kd_det and kd_desc")
                step = torch.load(os.path.join(run, "checkpoint.pt"), map_location="cpu")["step"]
                check(step == 3 and "stopped after step 3 of the 4-step schedule" in log,
                      f"--stop-after 3 of a 4-step schedule ends at step {step}")

    # 5. augmentations
    rng = np.random.default_rng(3)
    easy = [photometric.random_degradation(rng) for _ in range(200)]
    check(all(d.shadow == 0 and d.flicker_depth == 0 for d in easy), "hard=False draws no shadow or flicker")
    hard = [photometric.random_degradation(rng, hard=True) for _ in range(200)]
    n_sh = sum(d.shadow > 0 for d in hard)
    n_fl = sum(d.flicker_depth > 0 for d in hard)
    check(40 < n_sh < 120 and 20 < n_fl < 80, f"hard=True: {n_sh} shadows and {n_fl} flickers of 200")
    m = photometric.shadow_mask(120, 160, 0.6, 5)
    check(float(m.min()) >= 0.4 - 1e-6 and float(m.max()) <= 1 + 1e-6 and float(m.min()) < 0.9,
          f"shadow mask in [0.4, 1] and darkens (min {float(m.min()):.2f})")
    f = photometric.flicker_bands(120, 160, 0.2, 30.0, 0.0)
    check(abs(float(f.max()) - 1.2) < 0.01 and abs(float(f.min()) - 0.8) < 0.01, "flicker bands of depth 0.2")
    d = photometric.Degradation(light=0.5, gain=2.0)
    e = photometric.exposure_step(np.random.default_rng(4), d)
    ratio = e.light / d.light
    others = {k: v for k, v in vars(e).items() if k != "light"} == {k: v for k, v in vars(d).items() if k != "light"}
    check(0.4 <= ratio <= 2.5 and ratio != 1.0 and others, f"exposure step scales the light only (x{ratio:.2f})")
    img = np.full((64, 96), 120, np.float32)
    out = photometric.degrade(img, photometric.Degradation(shadow=0.5, shadow_seed=2, noise=False), rng)
    check(float(out.min()) < 100 and float(out.max()) == 120, "a shadow darkens part of the image only")

    print("test_distill: " + ("FAILED: " + "; ".join(failures) if failures else "all passed"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
