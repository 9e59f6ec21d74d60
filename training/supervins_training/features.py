"""Keypoints and descriptors of our SuperPoint for the matcher's training and the evaluation."""

from typing import Dict, Optional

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

    The projections by H (and its inverse) labelled by labels_from_projections; a projection that
    leaves the other view is unmatchable.
    """
    Ht = torch.from_numpy(H).float()

    def project(k, Hm):
        p = torch.cat([k, torch.ones(len(k), 1)], 1) @ Hm.T
        return p[:, :2] / p[:, 2:3]

    def outside(p):
        return (p[:, 0] < 0) | (p[:, 0] > width - 1) | (p[:, 1] < 0) | (p[:, 1] > height - 1)

    p01 = project(k0, Ht)
    p10 = project(k1, torch.linalg.inv(Ht))
    return labels_from_projections(k0, k1, p01, p10, outside(p01), outside(p10), match_px=match_px,
                                   unmatched_px=unmatched_px)


def labels_from_projections(k0: torch.Tensor, k1: torch.Tensor, p01: torch.Tensor, p10: torch.Tensor,
                            unmatchable0: torch.Tensor, unmatchable1: torch.Tensor,
                            ignore0: Optional[torch.Tensor] = None, ignore1: Optional[torch.Tensor] = None,
                            match_px: float = 3.0, unmatched_px: float = 5.0):
    """Ground-truth labels of one pair from the true projections of each view's keypoints into the other.

    k0 [M,2], k1 [N,2]: keypoints; p01 [M,2]: where k0 lands in view 1, p10 [N,2]: k1 in view 0
    (any geometry: a homography, or depth and poses). unmatchable0/1 [M]/[N]: the point has no
    counterpart in the other view (its projection leaves it, or is occluded there). ignore0/1:
    the true projection is unknown (no usable depth); such a point is labelled -2 and so is a
    point of the other view that would otherwise be unmatchable only because its nearest
    counterpart is one of them (its true partner may be that point).

    Returns matches0 [M], matches1 [N]: the index of the match, -1 unmatchable, -2 ignore. A
    keypoint is matched to the keypoint of the other view nearest to its projection when that is
    mutual and within match_px (both projections must be close: the distance is the larger of
    the two); unmatchable when unmatchable0/1 says so or no keypoint is within unmatched_px;
    ignored in between (neither a match nor a clear non-match).
    """
    far = 1e6  # unknown projections take part in no distance
    unknown0 = ignore0 if ignore0 is not None else torch.zeros(len(k0), dtype=torch.bool)
    unknown1 = ignore1 if ignore1 is not None else torch.zeros(len(k1), dtype=torch.bool)
    p01 = torch.where(unknown0[:, None] | ~torch.isfinite(p01), torch.full_like(p01, far), p01)
    p10 = torch.where(unknown1[:, None] | ~torch.isfinite(p10), torch.full_like(p10, far), p10)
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
    m0[(min0 > unmatched_px) | unmatchable0] = -1
    m1[(min1 > unmatched_px) | unmatchable1] = -1
    if ignore0 is not None or ignore1 is not None:
        near_unknown0 = (d0[:, unknown1] < unmatched_px).any(1)  # k0 lands next to an unknown k1
        near_unknown1 = (d1[:, unknown0] < unmatched_px).any(1)
        m0[(m0 == -1) & near_unknown0 & ~unmatchable0] = -2
        m1[(m1 == -1) & near_unknown1 & ~unmatchable1] = -2
        m0[unknown0] = -2
        m1[unknown1] = -2
    return m0, m1
