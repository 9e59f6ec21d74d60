#!/usr/bin/python3
"""Stage 4: the LightGlue-architecture matcher on pairs of our SuperPoint features.

    LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 \\
    /usr/bin/python3 training/train_lightglue.py --superpoint training/runs/superpoint/model.pt \\
        --labels training/data/ha_*.npz [--steps N] [--device cuda]

Homography pairs are training crops and their warps by random homographies — 70 % the small inter-frame
motion of a camera at 20 Hz (what the VIO front end matches every frame), 30 % wide view changes
(loop closure, re-detection after blur) — with the project's degradations applied to each view
independently. The frozen SuperPoint gives the top-n keypoints of each view; the ground truth
comes from the homography (supervins_training.features.ground_truth_matches). Loss, as in the
official training: the assignment NLL after every layer (deep supervision, so that adaptive depth
can exit early) plus the token-confidence BCE (does the layer's prediction already equal the
final one). Resumable.

With --sim-sequences DIR (round 4), a fraction of every batch (--sim-fraction) are simulator frame
pairs instead: two cam0 frames of one sequence generated with `supervins sim --depth`, sampled with
VIO's motion statistics (supervins_training.sim_pairs.PairSampler: mostly 1-3 frames apart at
20 Hz, some up to 2 s), at full resolution (752x480) with the same number of keypoints per view
as the crops (256, the density of the front end's 300 per frame), and the ground truth from the
rendered depth and the exact poses (sim_pairs.ground_truth_matches). They are not degraded
further: the presets (dark, blur, dark_blur, fast) already are the sensor's degradations.
"""

import argparse
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_models.lightglue import normalize_keypoints  # noqa: E402
from supervins_training import common, features, homographies, losses, photometric, sim_pairs  # noqa: E402

# The project's matcher (see models/MODEL_CARD.md): SuperPoint-128 descriptors, 4 layers, 4 heads.
LIGHTGLUE_DIM = 128
LIGHTGLUE_LAYERS = 4
LIGHTGLUE_HEADS = 4


def make_views(image, rng, vio_fraction, degrade_p):
    h, w = image.shape
    r = homographies.VIO_MOTION if rng.uniform() < vio_fraction else homographies.WIDE
    H = homographies.sample_homography(rng, w, h, r)
    img0 = image.astype(np.float32)
    img1 = homographies.warp_image(img0, H, w, h, border_value=float(rng.uniform(0, 255)))
    out = []
    for img in (img0, img1):
        if rng.uniform() < degrade_p:
            img = photometric.degrade(img, photometric.random_degradation(rng), rng)
        out.append(img / 255.0)
    return out[0], out[1], H


def layer_norm_in_fp32(model: torch.nn.Module) -> None:
    """torch 1.13's CPU autocast leaves layer_norm out: a bf16 input with fp32 weights fails. A
    pre-hook feeds LayerNorm fp32 (its output then goes back to bf16 in the next Linear), which
    makes bf16 autocast usable for the matcher: 5x faster than fp32 on this CPU."""
    for m in model.modules():
        if isinstance(m, torch.nn.LayerNorm):
            m.register_forward_pre_hook(lambda module, inputs: tuple(x.float() for x in inputs))


def run_layers(model: sm.LightGlue, k0, d0, k1, d1, size, device, bf16: bool):
    """Full-depth forward returning every layer's log-assignment (always fp32: the loss needs
    accurate log-probabilities) and token confidences; the transformer layers run under bf16
    autocast when enabled."""
    with common.autocast(device, bf16):
        d0, d1 = model.input_proj(d0), model.input_proj(d1)
        e0 = model.posenc(normalize_keypoints(k0, size))
        e1 = model.posenc(normalize_keypoints(k1, size))
    assignments, tokens = [], []
    for i in range(model.n_layers):
        with common.autocast(device, bf16):
            d0, d1 = model.transformers[i](d0, d1, e0, e1)
        f0, f1 = d0.float(), d1.float()
        assignments.append(model.log_assignment[i](f0, f1)[0])
        if i < model.n_layers - 1:
            # As in the official training (glue-factory's TokenConfidence.loss): the confidence
            # head sees detached descriptors, so its loss trains the head only and never pulls the
            # matcher's representation towards "easy to predict" (round 3; rounds 1-2 let it flow).
            tokens.append(list(model.token_confidence[i](f0.detach(), f1.detach())))
    return assignments, tokens


def confidence_loss(tokens, assignments):
    """Token-confidence BCE of the official training: the target of a token's confidence at layer
    l is whether its prediction at layer l (argmax of its assignment row or column, dustbin
    included) equals the final layer's; averaged over the L-1 layers with a head."""
    final = assignments[-1].detach()
    f0, f1 = final[:, :-1, :].argmax(-1), final[:, :, :-1].argmax(-2)
    total = 0.0
    for (c0, c1), la in zip(tokens, assignments[:-1]):
        la = la.detach()
        ok0 = (la[:, :-1, :].argmax(-1) == f0).float()
        ok1 = (la[:, :, :-1].argmax(-2) == f1).float()
        c0, c1 = c0.clamp(1e-6, 1 - 1e-6), c1.clamp(1e-6, 1 - 1e-6)
        total = total + 0.5 * (F.binary_cross_entropy(c0, ok0) + F.binary_cross_entropy(c1, ok1))
    return total / max(len(tokens), 1)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    common.add_common_args(parser, "lightglue")
    parser.add_argument("--superpoint", default=os.path.join(common.RUNS_DIR, "superpoint", "model.pt"))
    parser.add_argument("--labels", required=True, help="stage 2 output (.npz): its crops are the images")
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--batch", type=int, default=8, help="pairs per step")
    parser.add_argument("--keypoints", type=int, default=256, help="per 240x320 view (~ 1024 per 752x480 frame)")
    parser.add_argument("--lr", type=float, default=5e-4)
    parser.add_argument("--vio-fraction", type=float, default=0.7)
    parser.add_argument("--degrade-p", type=float, default=0.7)
    parser.add_argument("--checkpoint-every", type=int, default=50)
    parser.add_argument("--sim-sequences", default="",
                        help="folder of simulator sequences written with --depth (or one sequence): mix their frame "
                             "pairs into every batch")
    parser.add_argument("--sim-fraction", type=float, default=0.5, help="share of each batch from --sim-sequences")
    parser.add_argument("--init", default="",
                        help="start from these matcher weights (e.g. the previous round's: attention and positional "
                             "encoding carry over, the input projection adapts to the new descriptors)")
    args = parser.parse_args()
    device = common.setup(args)
    ckpt_path = os.path.join(args.run_dir, "checkpoint.pt")
    bf16 = not args.no_bf16

    sp = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM,
                       keypoint_threshold=0.005)
    sp.load_state_dict(common.load_weights(args.superpoint))
    sp = sp.to(device).to(memory_format=torch.channels_last).eval()
    model = sm.LightGlue(input_dim=common.SUPERPOINT_DESCRIPTOR_DIM, descriptor_dim=LIGHTGLUE_DIM,
                         n_layers=LIGHTGLUE_LAYERS, num_heads=LIGHTGLUE_HEADS).to(device)
    layer_norm_in_fp32(model)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=args.steps,
                                                pct_start=max(0.05, 3.0 / args.steps))
    start = 0
    state = common.load_checkpoint(ckpt_path, args.fresh)
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
        start = state["step"]
    elif args.init:
        model.load_state_dict(common.load_weights(args.init))
    progress = common.Progress(args.steps, start, os.path.join(args.run_dir, "log.txt"))
    progress.message(f"lightglue: steps {start}..{args.steps}, {args.batch} pairs/step, {args.keypoints} keypoints, "
                     f"device {device}, bf16 {bf16}")
    images = np.load(args.labels)["images"]
    n_sim = 0
    if args.sim_sequences:
        if not 0.0 < args.sim_fraction <= 1.0:
            parser.error("--sim-fraction must be in (0, 1]")
        sampler = sim_pairs.PairSampler(sim_pairs.load_cameras(args.sim_sequences))
        n_sim = int(round(args.batch * args.sim_fraction))
        progress.message(f"lightglue: {n_sim} of {args.batch} pairs per step from {len(sampler.cameras)} simulator "
                         f"sequences in {args.sim_sequences} ({sum(len(c) for c in sampler.cameras)} frames)")
    n_hom = args.batch - n_sim

    model.train()
    for step in range(start, args.steps):
        rng = np.random.default_rng([args.seed, step])
        parts = []  # (features of view 0, of view 1, labels, image size) of each kind of pair
        if n_hom:
            idx = rng.integers(0, len(images), n_hom)
            views = [make_views(images[i], rng, args.vio_fraction, args.degrade_p) for i in idx]
            h, w = images.shape[1:]
            im0 = torch.from_numpy(np.stack([v[0] for v in views])[:, None]).float()
            im1 = torch.from_numpy(np.stack([v[1] for v in views])[:, None]).float()
            f0 = features.extract_fixed(sp, im0, args.keypoints, rng, device, bf16)
            f1 = features.extract_fixed(sp, im1, args.keypoints, rng, device, bf16)
            gt = [features.ground_truth_matches(f0["keypoints"][b], f1["keypoints"][b], views[b][2], w, h)
                  for b in range(n_hom)]
            parts.append((f0, f1, gt, (w, h)))
        if n_sim:
            sim_rng = np.random.default_rng([args.seed, step, 1])  # the homography pairs stay as without sim
            pairs = [sampler.sample(sim_rng) for _ in range(n_sim)]
            im0 = torch.from_numpy(np.stack([c.image(a) for c, a, _ in pairs])[:, None]).float() / 255.0
            im1 = torch.from_numpy(np.stack([c.image(b) for c, _, b in pairs])[:, None]).float() / 255.0
            f0 = features.extract_fixed(sp, im0, args.keypoints, sim_rng, device, bf16)
            f1 = features.extract_fixed(sp, im1, args.keypoints, sim_rng, device, bf16)
            gt = [sim_pairs.ground_truth_matches(c, a, b, f0["keypoints"][i], f1["keypoints"][i])
                  for i, (c, a, b) in enumerate(pairs)]
            parts.append((f0, f1, gt, (im0.shape[-1], im0.shape[-2])))

        def cat(key, view):
            return torch.cat([p[view][key] for p in parts]).to(device)

        gt0 = torch.stack([g[0] for p in parts for g in p[2]]).to(device)
        gt1 = torch.stack([g[1] for p in parts for g in p[2]]).to(device)
        size = torch.tensor([p[3] for p in parts for _ in p[2]], dtype=torch.float32, device=device)  # [B,2]
        assignments, tokens = run_layers(model, cat("keypoints", 0), cat("descriptors", 0), cat("keypoints", 1),
                                         cat("descriptors", 1), size, device, bf16)
        nll = sum(losses.assignment_nll(la, gt0, gt1) for la in assignments) / len(assignments)
        conf = confidence_loss(tokens, assignments)
        loss = nll + conf
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
        final_nll = float(losses.assignment_nll(assignments[-1].detach(), gt0, gt1))
        stats = {"loss": float(loss), "nll_last": final_nll, "conf": float(conf),
                 "gt_matches": float((gt0 >= 0).sum()) / args.batch}
        if n_sim:
            stats["gt_sim"] = float((gt0[n_hom:] >= 0).sum()) / n_sim
            stats["nll_sim"] = float(losses.assignment_nll(assignments[-1][n_hom:].detach(), gt0[n_hom:], gt1[n_hom:]))
        progress.update(step, stats)
        if (step + 1) % args.checkpoint_every == 0 or step + 1 == args.steps:
            common.save_checkpoint(ckpt_path, {"model": model.state_dict(), "optimizer": opt.state_dict(),
                                               "scheduler": sched.state_dict(), "step": step + 1})
    torch.save(model.state_dict(), os.path.join(args.run_dir, "model.pt"))
    progress.message(f"lightglue: done, weights in {os.path.join(args.run_dir, 'model.pt')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
