"""Losses of SuperPoint (detector cross-entropy, descriptor) and LightGlue (assignment NLL)."""

import torch
import torch.nn.functional as F


def cell_labels(keypoint_map: torch.Tensor, generator: torch.Generator = None) -> torch.Tensor:
    """Full-resolution keypoint map [B,H,W] (1 = keypoint) -> class per 8x8 cell [B,H/8,W/8].

    Class dy*8+dx is the keypoint's position inside the cell (the order the detector head's
    pixel shuffle uses), 64 is "no keypoint" (dustbin). Cells with several keypoints take one at
    random (SuperPoint's rule).
    """
    b, h, w = keypoint_map.shape
    t = keypoint_map.reshape(b, h // 8, 8, w // 8, 8).permute(0, 1, 3, 2, 4).reshape(b, h // 8, w // 8, 64)
    noise = torch.rand(t.shape, generator=generator, device=t.device) * 0.1
    t = torch.cat([t.float() * 2 + noise, torch.ones_like(t[..., :1])], -1)
    return t.argmax(-1)


def detector_loss(logits: torch.Tensor, labels: torch.Tensor, valid_cells: torch.Tensor = None) -> torch.Tensor:
    """Cross-entropy of the 65-way cell classifier; cells outside `valid_cells` ([B,h,w] bool) are ignored."""
    loss = F.cross_entropy(logits.float(), labels, reduction="none")
    if valid_cells is None:
        return loss.mean()
    v = valid_cells.float()
    return (loss * v).sum() / v.sum().clamp(min=1)


def sample_dense(desc: torch.Tensor, pts: torch.Tensor) -> torch.Tensor:
    """Bilinear sampling of dense maps desc [B,D,h,w] at pixel points pts [B,N,2] -> [B,N,D],
    L2-normalised, with exactly the inference convention (supervins_models.superpoint.sample_descriptors)."""
    b, d, h, w = desc.shape
    s = 8
    kp = pts - s / 2 + 0.5
    kp = kp / torch.tensor([(w * s - s / 2 - 0.5), (h * s - s / 2 - 0.5)], device=pts.device, dtype=pts.dtype)
    kp = kp * 2 - 1
    out = F.grid_sample(desc.float(), kp[:, :, None, :].float(), mode="bilinear", align_corners=True)[..., 0]
    return F.normalize(out, p=2, dim=1).transpose(1, 2)


def cell_centres(h: int, w: int, device) -> torch.Tensor:
    """Pixel centres of the 8x8 cells [h*w, 2] (x, y), row-major (the descriptor map's order)."""
    ys, xs = torch.meshgrid(torch.arange(h, device=device), torch.arange(w, device=device), indexing="ij")
    return torch.stack([xs, ys], -1).reshape(-1, 2).float() * 8 + 3.5


def descriptor_nce(desc0: torch.Tensor, desc1: torch.Tensor, pts01: torch.Tensor, valid: torch.Tensor,
                   temperature: float = 0.05, exclusion_px: float = 8.0) -> torch.Tensor:
    """InfoNCE from the cells of view 0 to view 1.

    desc0, desc1 [B,D,h,w] L2-normalised dense descriptors; pts01 [B,h*w,2] where the centre of each
    view-0 cell lands in view 1 (pixels); valid [B,h*w] those that land inside view 1. The positive
    is view 1's descriptor interpolated at that point (the same sampling as inference); the
    negatives are every cell of view 1 farther than `exclusion_px` from it (nearer cells describe
    nearly the same place and must not be pushed away). A softmax version of SuperPoint's hinge
    loss: it needs no margins, and every cell of the other view is a negative.
    """
    b, d, h, w = desc0.shape
    f0 = desc0.flatten(2).transpose(1, 2).float()  # [B,N,D]
    f1 = desc1.flatten(2).transpose(1, 2).float()
    positive = (f0 * sample_dense(desc1, pts01)).sum(-1, keepdim=True)  # [B,N,1]
    negatives = torch.einsum("bnd,bmd->bnm", f0, f1)
    centres = cell_centres(h, w, desc0.device)
    near = torch.cdist(pts01.float(), centres[None].expand(b, -1, -1)) < exclusion_px
    negatives = negatives.masked_fill(near, -1e4)
    logits = torch.cat([positive, negatives], -1) / temperature
    loss = torch.logsumexp(logits, -1) - logits[..., 0]
    v = valid.float()
    return (loss * v).sum() / v.sum().clamp(min=1)


def assignment_nll(log_assignment: torch.Tensor, gt_matches0: torch.Tensor, gt_matches1: torch.Tensor) -> torch.Tensor:
    """LightGlue's loss: negative log-likelihood of the ground-truth assignment.

    log_assignment [B,M+1,N+1]; gt_matches0 [B,M] index in view 1, -1 unmatchable (dustbin),
    -2 ignore (ambiguous); gt_matches1 [B,N] the same for view 1. Positive and negative terms are
    averaged separately and weighted equally, as in the official training code.
    """
    b, m1, n1 = log_assignment.shape
    m, n = m1 - 1, n1 - 1
    pos0 = gt_matches0 >= 0
    idx = gt_matches0.clamp(min=0)
    lp = torch.gather(log_assignment[:, :m, :n], 2, idx[..., None])[..., 0]
    nll_pos = -(lp * pos0).sum(1) / pos0.sum(1).clamp(min=1)
    neg0 = gt_matches0 == -1
    neg1 = gt_matches1 == -1
    ln0 = log_assignment[:, :m, n]
    ln1 = log_assignment[:, m, :n]
    nll_neg = -((ln0 * neg0).sum(1) + (ln1 * neg1).sum(1)) / (neg0.sum(1) + neg1.sum(1)).clamp(min=1)
    return (0.5 * nll_pos + 0.5 * nll_neg).mean()
