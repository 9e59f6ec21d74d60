#!/usr/bin/python3
"""Stage 1: MagicPoint — the SuperPoint detector pre-trained on synthetic shapes.

    LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 \\
    /usr/bin/python3 training/train_magicpoint.py [--steps N] [--device cuda]

The synthetic images (supervins_training/synthetic_shapes.py) are generated once into
training/data/ and reused; each batch is augmented with the project's degradations (low light
with sensor noise, motion/defocus blur, gamma, contrast) so that the detector is robust from the
start. Only the encoder and the detector head learn here (the descriptor head is untouched).
Checkpoints (every --checkpoint-every steps) are resumed automatically.
"""

import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_training import common, losses, photometric  # noqa: E402
from supervins_training.synthetic_shapes import ShapesConfig, generate  # noqa: E402


def shapes_dataset(count: int, seed: int, cfg: ShapesConfig, log) -> dict:
    path = os.path.join(common.DATA_DIR, f"shapes_{count}_{cfg.height}x{cfg.width}_seed{seed}.npz")
    if os.path.exists(path):
        data = np.load(path)
        return {"images": data["images"], "keypoints": data["keypoints"]}
    os.makedirs(common.DATA_DIR, exist_ok=True)
    rng = np.random.default_rng(seed)
    images = np.zeros((count, cfg.height, cfg.width), np.uint8)
    kmaps = np.zeros((count, cfg.height, cfg.width), bool)
    for i in range(count):
        images[i], corners = generate(rng, cfg)
        c = np.round(corners).astype(int)
        c = c[(c[:, 0] >= 0) & (c[:, 0] < cfg.width) & (c[:, 1] >= 0) & (c[:, 1] < cfg.height)]
        kmaps[i, c[:, 1], c[:, 0]] = True
        if (i + 1) % 2000 == 0:
            log(f"synthetic shapes: {i + 1}/{count}")
    tmp = path + ".tmp.npz"
    np.savez(tmp, images=images, keypoints=kmaps)
    os.replace(tmp, path)
    return {"images": images, "keypoints": kmaps}


def batch(data: dict, rng: np.random.Generator, size: int, degrade_p: float):
    idx = rng.integers(0, len(data["images"]), size)
    imgs, kps = [], []
    for i in idx:
        img = data["images"][i].astype(np.float32)
        kp = data["keypoints"][i]
        if rng.uniform() < 0.5:
            img, kp = img[:, ::-1], kp[:, ::-1]
        if rng.uniform() < degrade_p:
            img = photometric.degrade(img, photometric.random_degradation(rng), rng)
        imgs.append(np.ascontiguousarray(img) / 255.0)
        kps.append(np.ascontiguousarray(kp))
    return torch.from_numpy(np.stack(imgs)[:, None]).float(), torch.from_numpy(np.stack(kps))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    common.add_common_args(parser, "magicpoint")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--lr", type=float, default=1e-3)
    parser.add_argument("--num-images", type=int, default=15000, help="synthetic images generated once")
    parser.add_argument("--degrade-p", type=float, default=0.6, help="fraction of degraded training images")
    parser.add_argument("--checkpoint-every", type=int, default=200)
    parser.add_argument("--init", default="", help="start from these weights (a continuation round; fresh LR schedule)")
    parser.add_argument("--stream", type=int, default=0,
                        help="batch stream id: a continuation round draws other batches than round 1 (0: round 1's)")
    parser.add_argument("--warmup", type=float, default=0.05, help="fraction of the steps spent raising the LR")
    args = parser.parse_args()
    device = common.setup(args)
    ckpt_path = os.path.join(args.run_dir, "checkpoint.pt")
    progress = None

    model = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)
    model = model.to(device).to(memory_format=torch.channels_last)
    detector_params = [p for n, p in model.named_parameters() if not n.startswith("convD")]
    opt = torch.optim.Adam(detector_params, lr=args.lr)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=args.steps, pct_start=args.warmup)
    start = 0
    state = common.load_checkpoint(ckpt_path, args.fresh)
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
        start = state["step"]
    elif args.init:
        model.load_state_dict(torch.load(args.init, map_location="cpu"))
    progress = common.Progress(args.steps, start, os.path.join(args.run_dir, "log.txt"))
    progress.message(f"magicpoint: steps {start}..{args.steps}, batch {args.batch}, device {device}, "
                     f"bf16 {not args.no_bf16}, threads {torch.get_num_threads()}")
    data = shapes_dataset(args.num_images, args.seed, ShapesConfig(), progress.message)

    model.train()
    for step in range(start, args.steps):
        # The stream depends on the step (not on resumption); --stream gives a continuation its own batches.
        rng = np.random.default_rng([args.seed, step] + ([args.stream] if args.stream else []))
        images, kmaps = batch(data, rng, args.batch, args.degrade_p)
        images = images.to(device).to(memory_format=torch.channels_last)
        labels = losses.cell_labels(kmaps.to(device))
        with common.autocast(device, not args.no_bf16):
            logits = model.forward_heads(images)["logits"]
        loss = losses.detector_loss(logits, labels)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        progress.update(step, {"loss": float(loss)})
        if (step + 1) % args.checkpoint_every == 0 or step + 1 == args.steps:
            common.save_checkpoint(ckpt_path, {"model": model.state_dict(), "optimizer": opt.state_dict(),
                                               "scheduler": sched.state_dict(), "step": step + 1})
    torch.save(model.state_dict(), os.path.join(args.run_dir, "model.pt"))
    progress.message(f"magicpoint: done, weights in {os.path.join(args.run_dir, 'model.pt')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
