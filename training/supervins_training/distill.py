"""Distillation from a pretrained teacher (round 5): XFeat's detector and descriptors -> our SuperPoint.

The teacher is read at training time from ../shared/weights (Apache-2.0, verlab/accelerated_features
weights in the noahzhy/xfeat_lightglue_onnx export; see models/MODEL_CARD.md) and converted in
memory with training/onnx_to_safetensors.extract: nothing of it is written into the repository, and
nothing of it is in our exported weights (the student's architecture is unchanged and the losses
below add no parameters).

Why XFeat fits SuperPoint cell for cell: its keypoint head is, like SuperPoint's detector, a 65-way
classifier per 8x8 cell (64 positions, dy*8+dx, + a dustbin) at 1/8 resolution, and its descriptors
are a dense 64-d map at 1/8, one per cell, the same cells as ours (for images whose sides are
multiples of 8; XFeat's inner 1/32 stage rounds up, and its features are interpolated back to 1/8).

* Detector: `detector_kl`, the KL divergence KL(teacher || student) of the 65-way cell
  distributions. The teacher's target is XFeat's cell softmax weighted by its reliability map
  (`teacher_targets`): the 64 position probabilities times the cell's reliability r, the rest of the
  mass (1 - r * sum) in the dustbin, which is how XFeat's own score (keypoint probability x
  reliability) ranks keypoints.
* Descriptors: `descriptor_relational`, a relational loss that needs no projection between our
  128-d and the teacher's 64-d spaces: for every cell of view 0, the softmax over view 1's cells of
  the cosine similarities (temperature tau) must match the teacher's, as a KL divergence. It
  distils the teacher's matching distribution across the pair (where it is confident and where a
  cell is ambiguous), not its coordinates.

The teacher sees the clean views of a pair; the student sees the degraded ones, so the student
learns to give in the dark and under blur what the teacher gives on the clean image.
"""

import os
from typing import Dict, Optional

import numpy as np
import torch
import torch.nn.functional as F

from . import common

TEACHER_DIR = os.path.join(os.path.dirname(common.REPO_DIR), "shared", "weights", "xfeat_lightglue_onnx")
DEFAULT_TEACHER = os.path.join(TEACHER_DIR, "xfeat_1024_640x360.onnx")


def load_xfeat_teacher(onnx_path: str = DEFAULT_TEACHER):
    """XFeatModel with the third-party weights of `onnx_path` (folded BatchNorm), eval mode, frozen."""
    import sys
    if not os.path.exists(onnx_path):
        raise FileNotFoundError(f"{onnx_path}: teacher weights not found (../shared/weights, see models/MODEL_CARD.md)")
    try:
        import onnx
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise SystemExit(f"--teacher needs python3-onnx to read {onnx_path}: {e}")
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from onnx_to_safetensors import extract
    import supervins_models as sm

    model = sm.XFeatModel(folded_batchnorm=True)
    weights = extract(onnx.load(onnx_path))
    model.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in weights.items()})
    model.eval()
    for p in model.parameters():
        p.requires_grad_(False)
    return model


@torch.no_grad()
def teacher_targets(teacher, images: torch.Tensor) -> Dict[str, torch.Tensor]:
    """images [B,1,H,W] in [0,1], H and W multiples of 8 -> 'prob' [B,65,H/8,W/8] (the
    reliability-weighted 65-way target, sums to 1 per cell) and 'desc' [B,64,H/8,W/8] (L2-normalised)."""
    feats, logits, heat = teacher(images.float())
    hc, wc = images.shape[-2] // 8, images.shape[-1] // 8
    if feats.shape[-2:] != (hc, wc) or logits.shape[-2:] != (hc, wc):
        raise ValueError(f"teacher maps {tuple(feats.shape[-2:])} do not match the {hc}x{wc} cells")
    p = F.softmax(logits.float(), 1)
    r = heat.float().clamp(0, 1)
    pos = p[:, :64] * r
    prob = torch.cat([pos, 1 - pos.sum(1, keepdim=True)], 1)
    return {"prob": prob, "desc": F.normalize(feats.float(), dim=1)}


def detector_kl(student_logits: torch.Tensor, teacher_prob: torch.Tensor,
                valid_cells: Optional[torch.Tensor] = None) -> torch.Tensor:
    """Mean over (valid) cells of KL(teacher || softmax(student_logits)), both [B,65,h,w]."""
    logq = F.log_softmax(student_logits.float(), 1)
    t = teacher_prob.float()
    kl = (t * (torch.log(t.clamp(min=1e-12)) - logq)).sum(1)  # [B,h,w]
    if valid_cells is None:
        return kl.mean()
    v = valid_cells.float()
    return (kl * v).sum() / v.sum().clamp(min=1)


def descriptor_relational(s0: torch.Tensor, s1: torch.Tensor, t0: torch.Tensor, t1: torch.Tensor,
                          valid0: Optional[torch.Tensor] = None, temperature: float = 0.1) -> torch.Tensor:
    """KL between the teacher's and the student's cross-view similarity distributions.

    s0, s1 [B,D,h,w] the student's L2-normalised dense descriptors of views 0 and 1; t0, t1
    [B,Dt,h,w] the teacher's (any Dt). For each cell i of view 0 (valid0 [B,h*w]: those counted),
    softmax_j(<s0_i, s1_j> / tau) against softmax_j(<t0_i, t1_j> / tau); mean KL(teacher || student).
    """
    def sims(a, b):
        return torch.einsum("bdn,bdm->bnm", a.flatten(2).float(), b.flatten(2).float()) / temperature

    logq = F.log_softmax(sims(s0, s1), -1)
    logp = F.log_softmax(sims(t0, t1), -1)
    kl = (logp.exp() * (logp - logq)).sum(-1)  # [B,N]
    if valid0 is None:
        return kl.mean()
    v = valid0.float()
    return (kl * v).sum() / v.sum().clamp(min=1)
