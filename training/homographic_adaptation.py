#!/usr/bin/python3
"""Stage 2: homographic adaptation — pseudo ground-truth keypoints on real photographs.

    /usr/bin/python3 training/homographic_adaptation.py --detector training/runs/magicpoint/model.pt

SuperPoint's self-supervision: the MagicPoint detector is run on many random homographic warps
of each training crop; the detector probabilities are warped back and averaged, which keeps the
points that are detected regardless of the view (repeatable) and suppresses the ones that are
not. The averaged map then gets NMS and a threshold; the surviving points are the labels of the
joint training (stage 3). Crops come from the training photographs only (photos.split_photos).

Output: training/data/ha_<photo fingerprint>_<crops>.npz with images [N,H,W] uint8 and keypoint
maps [N,H,W] bool. Resumable: finished chunks are kept in the run directory.
"""

import argparse
import os
import sys
import time

import cv2
import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import supervins_models as sm  # noqa: E402
from supervins_models.superpoint import simple_nms  # noqa: E402
from supervins_training import common, homographies, photos  # noqa: E402

ADAPTATION_RANGE = homographies.HomographyRange(max_rotation_deg=20.0, scale_range=(0.8, 1.3), max_translation=0.1,
                                                max_perspective=0.15)


def crops_for_training(n_per_photo: int, height: int, width: int, seed: int, min_fraction: float = 0.25,
                       max_fraction: float = 0.9):
    train, _ = photos.split_photos()
    out = []
    for i, p in enumerate(train):
        rng = np.random.default_rng([seed, i])
        out += photos.random_crops(photos.load_grey(p), n_per_photo, height, width, rng, min_fraction, max_fraction,
                                   min_texture=photos.MIN_TEXTURED_BLOCKS)
    return np.stack(out), photos.photo_fingerprint(train)


@torch.no_grad()
def adapt(model, image: np.ndarray, n_homographies: int, rng: np.random.Generator, device, bf16: bool):
    """Averaged detector probability [H,W] of `image` over identity + n random homographies."""
    h, w = image.shape
    Hs = [np.eye(3)] + [homographies.sample_homography(rng, w, h, ADAPTATION_RANGE) for _ in range(n_homographies)]
    warped = np.stack([homographies.warp_image(image.astype(np.float32), H, w, h) for H in Hs]) / 255.0
    x = torch.from_numpy(warped[:, None]).float().to(device).to(memory_format=torch.channels_last)
    with common.autocast(device, bf16):
        logits = model.forward_heads(x)["logits"]
    prob = sm.SuperPoint.logits_to_scores(logits.float()).cpu().numpy()
    acc = np.zeros((h, w), np.float32)
    count = np.zeros((h, w), np.float32)
    for H, p in zip(Hs, prob):
        inv = np.linalg.inv(H)
        seen = homographies.valid_mask(H, w, h, w, h, erode=3).astype(np.float32)
        acc += cv2.warpPerspective(p * seen, inv, (w, h), flags=cv2.INTER_LINEAR)
        count += cv2.warpPerspective(seen, inv, (w, h), flags=cv2.INTER_LINEAR)
    return acc / np.maximum(count, 1e-6)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    common.add_common_args(parser, "homographic_adaptation")
    parser.add_argument("--detector", default=os.path.join(common.RUNS_DIR, "magicpoint", "model.pt"))
    parser.add_argument("--crops-per-photo", type=int, default=26)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--homographies", type=int, default=15, help="random warps per crop (plus the identity)")
    parser.add_argument("--threshold", type=float, default=0.003,
                        help="on the averaged probability (our MagicPoint's peaks are low: 0.015 left ~15 points per crop)")
    parser.add_argument("--nms-radius", type=int, default=4)
    parser.add_argument("--max-keypoints", type=int, default=400)
    parser.add_argument("--crop-min", type=float, default=0.25, help="smallest crop, fraction of the photo's width")
    parser.add_argument("--crop-max", type=float, default=0.9, help="largest crop, fraction of the photo's width")
    parser.add_argument("--output", default="", help="default: training/data/ha_<fingerprint>_<n>.npz")
    args = parser.parse_args()
    device = common.setup(args)
    log = common.Progress(1, 0, os.path.join(args.run_dir, "log.txt")).message

    images, fingerprint = crops_for_training(args.crops_per_photo, args.height, args.width, args.seed, args.crop_min,
                                             args.crop_max)
    output = args.output or os.path.join(common.DATA_DIR, f"ha_{fingerprint}_{len(images)}.npz")
    if os.path.exists(output) and not args.fresh:
        log(f"homographic adaptation: {output} exists")
        return 0
    model = sm.SuperPoint(widths=common.SUPERPOINT_WIDTHS, descriptor_dim=common.SUPERPOINT_DESCRIPTOR_DIM)
    model.load_state_dict(common.load_weights(args.detector))
    model = model.to(device).to(memory_format=torch.channels_last).eval()

    chunk = 100
    kmaps = np.zeros(images.shape, bool)
    t0 = time.time()
    processed = 0
    for c0 in range(0, len(images), chunk):
        part = os.path.join(args.run_dir, f"chunk_{c0:05d}.npy")
        if os.path.exists(part) and not args.fresh:
            kmaps[c0:c0 + chunk] = np.load(part)
            continue
        for i in range(c0, min(c0 + chunk, len(images))):
            prob = adapt(model, images[i], args.homographies, np.random.default_rng([args.seed, i]), device,
                         not args.no_bf16)
            p = torch.from_numpy(prob)[None]
            nms = simple_nms(p, args.nms_radius)[0].numpy()
            b = 4
            nms[:b], nms[-b:], nms[:, :b], nms[:, -b:] = 0, 0, 0, 0
            ys, xs = np.nonzero(nms > args.threshold)
            order = np.argsort(-nms[ys, xs], kind="stable")[:args.max_keypoints]
            kmaps[i, ys[order], xs[order]] = True
        np.save(part, kmaps[c0:c0 + chunk])
        done = min(c0 + chunk, len(images))
        processed += done - c0
        rate = (time.time() - t0) / processed
        log(f"homographic adaptation: {done}/{len(images)} crops, {kmaps[:done].sum() / done:.0f} keypoints/crop, "
            f"{rate * (len(images) - done) / 60:.1f} min left")
    tmp = output + ".tmp.npz"
    np.savez_compressed(tmp, images=images, keypoints=kmaps)
    os.replace(tmp, output)
    log(f"homographic adaptation: wrote {output} ({len(images)} crops, {kmaps.sum() / len(images):.0f} keypoints/crop)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
