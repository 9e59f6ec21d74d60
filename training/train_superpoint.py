#!/usr/bin/python3
"""Stage 3: joint SuperPoint training — detector and descriptor on homography pairs.

    LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 \\
    /usr/bin/python3 training/train_superpoint.py --labels training/data/ha_*.npz \\
        --init training/runs/magicpoint/model.pt [--steps N] [--device cuda]

Each sample is a training crop with its homographic-adaptation keypoints (stage 2) and a warp of
it by a random homography (half of them the small inter-frame motion of VIO, half wide view
changes); both views are degraded independently with the project's conditions (low light with
shot/read noise, motion and defocus blur, gamma, contrast), so that the detector fires at the
same places and the descriptors agree across a dark, blurred view and a clean one.
Loss: the detector cross-entropy on both views (the warped labels in view 1; cells that do not
see the source are ignored) + an InfoNCE descriptor loss in both directions
(supervins_training.losses.descriptor_nce). Starts from the MagicPoint weights; resumable.

Keeping MagicPoint's localisation (round 2, see models/MODEL_CARD.md): in round 1 the descriptor
loss (~7, against ~1.2 for the detector) reshaped the shared encoder and the median distance of the
detections to synthetic corners went from 1.0 px (MagicPoint) to 2.3 px. So `--synthetic` adds
synthetic-shape images with their exact corner labels to every step (detector loss only),
`--freeze` keeps the full- and half-resolution stages (which carry the sub-cell position) as
MagicPoint trained them, and `--descriptor-weight` balances the two losses.

Freezing only conv1/conv2 was unstable: at LR 5e-4 the detector loss went 2.4 -> 146 by step 380
(the synthetic term 0.2 -> 22), and at LR 2e-4 with `--clip-grad 1` it still rose (2.5 -> 5.9 by
step 180, gradient norm 13 -> 428). The weights moved little (10-20 % in norm) but in directions
that raise the gain of every unnormalised conv layer (no batch norm), so the activations grew
layer after layer (conv4b 10 -> 330, logits 12 -> 2200). The round-2 recipe therefore freezes the
whole encoder (`--freeze conv1,conv2,conv3,conv4`): it keeps MagicPoint's features exactly, the
detector head learns the real photographs' pseudo labels (with the synthetic labels beside them)
and the descriptor head learns on top of the fixed features.

Round 3 lets the encoder learn again, stabilised one of two ways (probed in round 3, see
models/MODEL_CARD.md):
* `--batchnorm`: batch normalisation after every encoder conv during training only
  (supervins_training.batchnorm_encoder), initialised to reproduce the unnormalised network on a
  calibration batch and folded into the convs at the end (model.pt is the official architecture;
  model_bn.pt keeps the training parametrisation). The synthetic images are tiled 2x2 into
  photograph-sized images so that they share the photographs' forward pass and batch statistics.
* `--encoder-lr` (discriminative learning rates: the encoder learns at a much lower LR than the
  heads) with `--l2sp` (L2-SP: a penalty on the squared distance of the encoder weights to their
  initial values) and `--clip-grad`.
`--log-activations` adds the RMS of conv4b's output and of the logits to the log (the scale that
blew up in round 2).
"""

import argparse
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
import train_magicpoint  # noqa: E402
from supervins_training import batchnorm_encoder, common, homographies, losses, photometric  # noqa: E402
from supervins_training.synthetic_shapes import ShapesConfig  # noqa: E402


def make_pair(image: np.ndarray, kmap: np.ndarray, rng: np.random.Generator, degrade_p: float, hard: bool = False):
    h, w = image.shape
    r = homographies.VIO_MOTION if rng.uniform() < 0.5 else homographies.WIDE
    H = homographies.sample_homography(rng, w, h, r)
    img0 = image.astype(np.float32)
    img1 = homographies.warp_image(img0, H, w, h, border_value=float(rng.uniform(0, 255)))
    seen1 = homographies.valid_mask(H, w, h, w, h, erode=0)
    ys, xs = np.nonzero(kmap)
    pts1 = homographies.warp_points(np.stack([xs, ys], 1).astype(np.float64), H)
    p = np.round(pts1).astype(int)
    inside = (p[:, 0] >= 0) & (p[:, 0] < w) & (p[:, 1] >= 0) & (p[:, 1] < h)
    kmap1 = np.zeros_like(kmap)
    kmap1[p[inside, 1], p[inside, 0]] = True
    out = []
    for view, img in enumerate((img0, img1)):
        d = photometric.random_degradation(rng, hard) if rng.uniform() < degrade_p else None
        if hard and view == 1 and rng.uniform() < 0.5:  # an auto-exposure step between the two images
            d = photometric.exposure_step(rng, d if d is not None else photometric.Degradation())
        if d is not None:
            img = photometric.degrade(img, d, rng)
        out.append(img / 255.0)
    # A cell counts for the detector loss of view 1 only if all its pixels see the source.
    cells1 = seen1.reshape(h // 8, 8, w // 8, 8).min(axis=(1, 3)).astype(bool)
    # Where the centres of view-0 cells land in view 1 (and back), for the descriptor loss.
    ch, cw = h // 8, w // 8
    centres = losses.cell_centres(ch, cw, "cpu").numpy().astype(np.float64)
    p01 = homographies.warp_points(centres, H)
    p10 = homographies.warp_points(centres, np.linalg.inv(H))
    margin = 4

    def inside_view(q):
        return (q[:, 0] >= margin) & (q[:, 0] < w - margin) & (q[:, 1] >= margin) & (q[:, 1] < h - margin)

    return (out[0], out[1], kmap, kmap1, cells1, p01, inside_view(p01), p10, inside_view(p10) & seen1.reshape(
        ch, 8, cw, 8)[:, 3, :, 3].reshape(-1).astype(bool), img0 / 255.0, img1 / 255.0)


def batch(data, rng, size, degrade_p, hard=False, clean=False):
    """A batch of pairs: img0, img1 [B,1,H,W] (degraded), label maps, cells1, the cell warps; with
    `clean`, also the two views before degradation (the teacher's input) at the end."""
    idx = rng.integers(0, len(data["images"]), size)
    items = [make_pair(data["images"][i], data["keypoints"][i], rng, degrade_p, hard) for i in idx]
    cols = list(zip(*items))
    t = [torch.from_numpy(np.stack(c)) for c in cols]
    img0, img1 = t[0].float()[:, None], t[1].float()[:, None]
    out = [img0, img1, t[2], t[3], t[4], t[5].float(), t[6], t[7].float(), t[8]]
    if clean:
        out += [t[9].float()[:, None], t[10].float()[:, None]]
    return out


def tile_2x2(images: torch.Tensor, keypoints: torch.Tensor, height: int, width: int):
    """Groups of 4 synthetic images [4k,1,h,w] (and keypoint maps [4k,h,w]) -> k images of 2h x 2w
    (the photographs' size), so they run in the same batch as the photographs (one set of batch
    statistics). Tiles are multiples of 8 pixels, so the cells and their labels are unchanged."""
    n, _, h, w = images.shape
    if 2 * h != height or 2 * w != width or n % 4:
        raise ValueError(f"cannot tile {n} synthetic images of {h}x{w} into {height}x{width}")
    k = n // 4
    img = images.reshape(k, 2, 2, 1, h, w).permute(0, 3, 1, 4, 2, 5).reshape(k, 1, 2 * h, 2 * w)
    kp = keypoints.reshape(k, 2, 2, h, w).permute(0, 1, 3, 2, 4).reshape(k, 2 * h, 2 * w)
    return img, kp


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    common.add_common_args(parser, "superpoint")
    parser.add_argument("--labels", required=True, help="stage 2 output (.npz)")
    parser.add_argument("--init", default=os.path.join(common.RUNS_DIR, "magicpoint", "model.pt"))
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--batch", type=int, default=4, help="pairs per step")
    parser.add_argument("--lr", type=float, default=5e-4)
    parser.add_argument("--descriptor-weight", type=float, default=1.0)
    parser.add_argument("--degrade-p", type=float, default=0.7)
    parser.add_argument("--checkpoint-every", type=int, default=100)
    parser.add_argument("--synthetic", type=int, default=0,
                        help="synthetic-shape images (MagicPoint's data, exact corner labels) added to every step")
    parser.add_argument("--synthetic-weight", type=float, default=1.0)
    parser.add_argument("--synthetic-images", type=int, default=12000, help="size of MagicPoint's synthetic set")
    parser.add_argument("--clip-grad", type=float, default=0.0,
                        help="clip the gradient's global norm to this (0: off); with Adam it only damps outlier steps")
    parser.add_argument("--freeze", default="", help="comma-separated parameter-name prefixes kept fixed, e.g. conv1,conv2")
    parser.add_argument("--batchnorm", action="store_true",
                        help="BN after every encoder conv while training, folded into the convs in model.pt")
    parser.add_argument("--encoder-lr", type=float, default=0.0,
                        help="LR of the encoder convs (conv1a..conv4b); 0: the same as --lr")
    parser.add_argument("--l2sp", type=float, default=0.0,
                        help="weight of the L2-SP penalty sum ||w - w_init||^2 over the encoder weights (0: off)")
    parser.add_argument("--log-activations", action="store_true", help="log the RMS of conv4b's output and the logits")
    parser.add_argument("--init-descriptor", action="store_true",
                        help="keep the descriptor head of --init too (continuing a SuperPoint, not a MagicPoint)")
    parser.add_argument("--hard-augment", action="store_true",
                        help="round 5: shadows, flicker bands and auto-exposure steps between the views too")
    parser.add_argument("--teacher", default="",
                        help="distil from this XFeat ONNX file (e.g. ../shared/weights/xfeat_lightglue_onnx/"
                             "xfeat_1024_640x360.onnx); it sees the clean views, the student the degraded ones")
    parser.add_argument("--distill-detector-weight", type=float, default=1.0,
                        help="weight of KL(teacher || student) of the 65-way cell distributions")
    parser.add_argument("--distill-descriptor-weight", type=float, default=1.0,
                        help="weight of the relational descriptor loss (cross-view similarity distributions)")
    parser.add_argument("--distill-temperature", type=float, default=0.1)
    parser.add_argument("--stop-after", type=int, default=0,
                        help="end after this many steps of the --steps schedule (its LR schedule unchanged) and "
                             "write the weights as at the end (0: run the whole schedule)")
    args = parser.parse_args()
    device = common.setup(args)
    ckpt_path = os.path.join(args.run_dir, "checkpoint.pt")

    net = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)
    init = common.load_weights(args.init)
    # The descriptor head keeps its random initialisation (MagicPoint never trained it), unless
    # --init-descriptor (a trained SuperPoint, e.g. the shipped safetensors file).
    if args.init_descriptor:
        net.load_state_dict(init)
    else:
        net.load_state_dict({k: v for k, v in init.items() if not k.startswith("convD")}, strict=False)
    teacher = None
    if args.teacher:
        from supervins_training import distill
        teacher = distill.load_xfeat_teacher(args.teacher).to(device)
    encoder_names = batchnorm_encoder.ENCODER_CONVS
    encoder_init = {k: v.detach().clone().to(device) for k, v in net.state_dict().items()
                    if k.startswith(encoder_names) and k.endswith(".weight")}
    data = dict(np.load(args.labels))
    model = batchnorm_encoder.BatchNormSuperPoint(net) if args.batchnorm else net
    model = model.to(device).to(memory_format=torch.channels_last)
    frozen = tuple(p for p in args.freeze.split(",") if p)
    for name, param in net.named_parameters():
        param.requires_grad_(not name.startswith(frozen) if frozen else True)
    encoder_params = [p for n, p in net.named_parameters() if p.requires_grad and n.startswith(encoder_names)]
    other_params = [p for n, p in model.named_parameters() if p.requires_grad
                    and not any(p is q for q in encoder_params)]
    encoder_lr = args.encoder_lr if args.encoder_lr > 0 else args.lr
    groups = [{"params": other_params, "lr": args.lr}]
    if encoder_params:
        groups.append({"params": encoder_params, "lr": encoder_lr})
    opt = torch.optim.Adam(groups, lr=args.lr)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=[g["lr"] for g in groups], total_steps=args.steps,
                                                pct_start=max(0.05, 3.0 / args.steps))
    start = 0
    state = common.load_checkpoint(ckpt_path, args.fresh)
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
        start = state["step"]
    elif args.batchnorm:
        # Identity BNs on a calibration batch of the training distribution (seed apart from the steps').
        cal = batch(data, np.random.default_rng([args.seed, 10**6]), 8, args.degrade_p, args.hard_augment)
        model.calibrate(torch.cat([cal[0], cal[1]]).to(device))
    end = min(args.steps, args.stop_after) if args.stop_after > 0 else args.steps  # the last step of this run
    progress = common.Progress(end, start, os.path.join(args.run_dir, "log.txt"))
    progress.message(f"superpoint: steps {start}..{args.steps}, {args.batch} pairs/step, device {device}, "
                     f"bf16 {not args.no_bf16}")
    progress.message(f"superpoint: batchnorm {args.batchnorm}, LR heads {args.lr:g} encoder {encoder_lr:g}, "
                     f"L2-SP {args.l2sp:g}, clip {args.clip_grad:g}")
    progress.message(f"superpoint: {len(data['images'])} crops, {data['keypoints'].sum() / len(data['images']):.0f} "
                     f"labelled keypoints per crop; frozen: {frozen or 'none'}; synthetic images per step: {args.synthetic}")
    progress.message(f"superpoint: init {args.init} (descriptor head too: {args.init_descriptor}); hard augmentation "
                     f"{args.hard_augment}; teacher {args.teacher or 'none'}"
                     + (f" (detector KL x{args.distill_detector_weight:g}, relational descriptors "
                        f"x{args.distill_descriptor_weight:g}, tau {args.distill_temperature:g})" if teacher else ""))
    shapes = (train_magicpoint.shapes_dataset(args.synthetic_images, 0, ShapesConfig(), progress.message)
              if args.synthetic > 0 else None)

    model.train()
    for step in range(start, end):
        rng = np.random.default_rng([args.seed, step])
        items = [x.to(device) for x in batch(data, rng, args.batch, args.degrade_p, args.hard_augment,
                                             clean=teacher is not None)]
        img0, img1, k0, k1, cells1, p01, v01, p10, v10 = items[:9]
        images = torch.cat([img0, img1])
        skp = None
        if shapes is not None:
            simg, skp = train_magicpoint.batch(shapes, rng, args.synthetic, args.degrade_p)
            skp = skp.to(device)
            if args.batchnorm:  # one forward pass, one set of batch statistics
                simg, skp = tile_2x2(simg, skp, images.shape[-2], images.shape[-1])
                images = torch.cat([images, simg.to(device)])
        record = {} if args.log_activations and args.batchnorm else None
        with common.autocast(device, not args.no_bf16):
            if record is not None:
                heads = model.forward_heads(images.to(memory_format=torch.channels_last), record)
            else:
                heads = model.forward_heads(images.to(memory_format=torch.channels_last))
        b = img0.shape[0]
        logits = heads["logits"].float()
        desc = F.normalize(heads["descriptors_raw"].float(), p=2, dim=1)
        det = losses.detector_loss(logits[:b], losses.cell_labels(k0)) + losses.detector_loss(
            logits[b:2 * b], losses.cell_labels(k1), cells1)
        d0, d1 = desc[:b], desc[b:2 * b]  # the synthetic images (after 2b, with --batchnorm) have no pairs
        des = losses.descriptor_nce(d0, d1, p01, v01) + losses.descriptor_nce(d1, d0, p10, v10)
        loss = det + args.descriptor_weight * des
        syn = torch.zeros(())
        if shapes is not None:
            if args.batchnorm:
                slogits = logits[2 * b:]
            else:
                with common.autocast(device, not args.no_bf16):
                    slogits = model.forward_heads(simg.to(device).to(memory_format=torch.channels_last))["logits"]
            syn = losses.detector_loss(slogits.float(), losses.cell_labels(skp))
            loss = loss + args.synthetic_weight * syn
        kd_det, kd_desc = torch.zeros(()), torch.zeros(())
        if teacher is not None:
            target = distill.teacher_targets(teacher, torch.cat(items[9:11]))
            kd_det = distill.detector_kl(logits[:2 * b], target["prob"])
            kd_desc = distill.descriptor_relational(d0, d1, target["desc"][:b], target["desc"][b:], v01,
                                                    args.distill_temperature)
            loss = loss + args.distill_detector_weight * kd_det + args.distill_descriptor_weight * kd_desc
        l2sp = torch.zeros(())
        if args.l2sp > 0:
            params = dict(net.named_parameters())
            l2sp = sum(((params[k] - w0) ** 2).sum() for k, w0 in encoder_init.items() if params[k].requires_grad)
            loss = loss + args.l2sp * l2sp
        if args.log_activations and record is None:
            record = activation_scale(net, images[:2].to(memory_format=torch.channels_last))
        opt.zero_grad(set_to_none=True)
        loss.backward()
        trainable = [p for p in model.parameters() if p.requires_grad]
        gnorm = torch.nn.utils.clip_grad_norm_(trainable, args.clip_grad if args.clip_grad > 0 else float("inf"))
        opt.step()
        sched.step()
        values = {"loss": float(loss), "det": float(det), "desc": float(des), "syn": float(syn),
                  "gnorm": float(gnorm)}
        if teacher is not None:
            values["kd_det"] = float(kd_det)
            values["kd_desc"] = float(kd_desc)
        if args.l2sp > 0:
            values["l2sp"] = float(l2sp)
        if record is not None:
            values["act4b"] = float(record["conv4b"])
            values["logit"] = float(record["logits"])
        progress.update(step, values)
        if (step + 1) % args.checkpoint_every == 0 or step + 1 == end:
            common.save_checkpoint(ckpt_path, {"model": model.state_dict(), "optimizer": opt.state_dict(),
                                               "scheduler": sched.state_dict(), "step": step + 1})
    if end < args.steps:
        progress.message(f"superpoint: stopped after step {end} of the {args.steps}-step schedule (--stop-after)")
    if args.batchnorm:
        torch.save(model.state_dict(), os.path.join(args.run_dir, "model_bn.pt"))
        folded = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)
        folded.load_state_dict(batchnorm_encoder.fold({k: v.cpu() for k, v in model.state_dict().items()}))
        check = batch(data, np.random.default_rng([args.seed, 10**6 + 1]), 2, args.degrade_p, args.hard_augment)
        diff = batchnorm_encoder.check_fold(model.cpu().float(), folded, torch.cat([check[0], check[1]]))
        progress.message(f"superpoint: BN folded into the convs (relative difference to the BN model {diff:.2g})")
        torch.save(folded.state_dict(), os.path.join(args.run_dir, "model.pt"))
    else:
        torch.save(model.state_dict(), os.path.join(args.run_dir, "model.pt"))
    progress.message(f"superpoint: done, weights in {os.path.join(args.run_dir, 'model.pt')}")
    return 0


@torch.no_grad()
def activation_scale(net: sm.SuperPoint, images: torch.Tensor) -> dict:
    """RMS of conv4b's output and of the logits of the unnormalised model (for the log)."""
    x = images
    for name in batchnorm_encoder.ENCODER_CONVS:
        x = F.relu(getattr(net, name)(x))
        if name in batchnorm_encoder.POOL_AFTER:
            x = F.max_pool2d(x, 2, 2)
    logits = net.convPb(F.relu(net.convPa(x)))
    return {"conv4b": x.float().pow(2).mean().sqrt(), "logits": logits.float().pow(2).mean().sqrt()}


if __name__ == "__main__":
    sys.exit(main())
