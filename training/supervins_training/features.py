"""Keypoints and descriptors of our SuperPoint for the matcher's training and the evaluation."""

from typing import Dict

import numpy as np
import torch
import torch.nn.functional as F

import supervins_models as sm
from supervins_models.superpoint import sample_descriptors

from . import common


@torch.no_grad()
def extract_fixed(model: sm.SuperPoint, images: torch.Tensor, n: int, rng: np.random.Generator,
                  device: torch.device, bf16: bool) -> Dict[str, torch.Tensor]:
    """Top-n keypoints per image [B,n,2] and descriptors [B,n,D], padded with random points when
    an image has fewer (their descriptors are sampled from the dense map like any keypoint, so
    padding looks like weak detections, as in the official LightGlue training)."""
    model.config.max_keypoints = n
    with common.autocast(device, bf16):
        out = model(images.to(device).to(memory_format=torch.channels_last))
    b, _, h, w = images.shape
    kpts, descs = [], []
    for i in range(b):
        k = out["keypoints"][i].float().cpu()
        if len(k) < n:
            extra = torch.from_numpy(np.stack([rng.uniform(4, w - 5, n - len(k)),
                                               rng.uniform(4, h - 5, n - len(k))], 1)).float()
            k = torch.cat([k, extra])
        d = sample_descriptors(k, out["dense_descriptors"][i].float().cpu(), 8)
        kpts.append(k)
        descs.append(d)
    return {"keypoints": torch.stack(kpts), "descriptors": torch.stack(descs)}


def ground_truth_matches(k0: torch.Tensor, k1: torch.Tensor, H: np.ndarray, width: int, height: int,
                         match_px: float = 3.0, unmatched_px: float = 5.0):
    """Homography ground truth for one pair: matches0 [M], matches1 [N] (index, -1 unmatchable, -2 ignore).

    A keypoint is matched to the keypoint of the other view nearest to its projection when that
    is mutual and within match_px; unmatchable when the projection leaves the other view or no
    keypoint is within unmatched_px; ignored in between (neither a match nor a clear non-match).
    """
    Ht = torch.from_numpy(H).float()

    def project(k, Hm):
        p = torch.cat([k, torch.ones(len(k), 1)], 1) @ Hm.T
        return p[:, :2] / p[:, 2:3]

    p01 = project(k0, Ht)
    p10 = project(k1, torch.linalg.inv(Ht))
    d0 = torch.cdist(p01, k1)  # [M,N] in view 1
    d1 = torch.cdist(p10, k0)  # [N,M] in view 0
    dist = torch.maximum(d0, d1.T)  # symmetric: both projections must be close
    nn0 = dist.argmin(1)
    nn1 = dist.argmin(0)
    ar0 = torch.arange(len(k0))
    ar1 = torch.arange(len(k1))
    mutual0 = nn1[nn0] == ar0
    mutual1 = nn0[nn1] == ar1
    min0 = dist.min(1).values
    min1 = dist.min(0).values
    m0 = torch.full((len(k0),), -2, dtype=torch.long)
    m1 = torch.full((len(k1),), -2, dtype=torch.long)
    m0[mutual0 & (min0 < match_px)] = nn0[mutual0 & (min0 < match_px)]
    m1[mutual1 & (min1 < match_px)] = nn1[mutual1 & (min1 < match_px)]

    def outside(p):
        return (p[:, 0] < 0) | (p[:, 0] > width - 1) | (p[:, 1] < 0) | (p[:, 1] > height - 1)

    m0[(min0 > unmatched_px) | outside(p01)] = -1
    m1[(min1 > unmatched_px) | outside(p10)] = -1
    return m0, m1
