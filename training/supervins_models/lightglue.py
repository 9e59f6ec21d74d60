"""LightGlue (Lindenberger et al., ICCV 2023): the official architecture, our own code.

Module names and hence state-dict keys are those of cvg/LightGlue (`input_proj`, `posenc.Wr`,
`transformers.{i}.self_attn.{Wqkv,out_proj,ffn}`, `transformers.{i}.cross_attn.{to_qk,to_v,
to_out,ffn}`, `log_assignment.{i}.{final_proj,matchability}`, `token_confidence.{i}.token.0`).
The released `superpoint_lightglue.pth` uses the older names `self_attn.{i}` / `cross_attn.{i}`;
`rename_official_keys` maps them as the official loader does. The same class with
input_dim=64, descriptor_dim=96, num_heads=1 is XFeat's LighterGlue.

The forward pass reproduces the official inference semantics, including adaptive depth (early
exit when enough tokens are confident) and adaptive width (pruning of points that are confidently
unmatchable). `pruning_min_keypoints` is the official per-device threshold (-1 on CPU: prune at
any size).
"""

import math
from typing import Dict, List, Optional

import torch
import torch.nn.functional as F
from torch import nn


def normalize_keypoints(kpts: torch.Tensor, size: torch.Tensor) -> torch.Tensor:
    """Pixels -> centred coordinates scaled by half the longer image side. size is (w, h)."""
    size = size.to(kpts)
    shift = size / 2
    scale = size.max(-1).values / 2
    return (kpts - shift[..., None, :]) / scale[..., None, None]


def rotate_half(x: torch.Tensor) -> torch.Tensor:
    x = x.unflatten(-1, (-1, 2))
    x1, x2 = x.unbind(dim=-1)
    return torch.stack((-x2, x1), dim=-1).flatten(start_dim=-2)


def apply_cached_rotary_emb(freqs: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    return (t * freqs[0]) + (rotate_half(t) * freqs[1])


class LearnableFourierPositionalEncoding(nn.Module):
    def __init__(self, M: int, dim: int, F_dim: Optional[int] = None, gamma: float = 1.0):
        super().__init__()
        F_dim = F_dim if F_dim is not None else dim
        self.gamma = gamma
        self.Wr = nn.Linear(M, F_dim // 2, bias=False)
        nn.init.normal_(self.Wr.weight.data, mean=0, std=self.gamma**-2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x [B,N,M] -> rotary cos/sin [2,B,1,N,F_dim], each frequency repeated twice."""
        projected = self.Wr(x)
        cosines, sines = torch.cos(projected), torch.sin(projected)
        emb = torch.stack([cosines, sines], 0).unsqueeze(-3)
        return emb.repeat_interleave(2, dim=-1)


class TokenConfidence(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.token = nn.Sequential(nn.Linear(dim, 1), nn.Sigmoid())

    def forward(self, desc0, desc1):
        return self.token(desc0.detach()).squeeze(-1), self.token(desc1.detach()).squeeze(-1)


def attention(q, k, v):
    scale = q.shape[-1] ** -0.5
    sim = torch.einsum("...id,...jd->...ij", q, k) * scale
    return torch.einsum("...ij,...jd->...id", F.softmax(sim, -1), v)


def _ffn(dim: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(2 * dim, 2 * dim), nn.LayerNorm(2 * dim, elementwise_affine=True), nn.GELU(),
                         nn.Linear(2 * dim, dim))


class SelfBlock(nn.Module):
    def __init__(self, embed_dim: int, num_heads: int, bias: bool = True):
        super().__init__()
        assert embed_dim % num_heads == 0
        self.embed_dim = embed_dim
        self.num_heads = num_heads
        self.Wqkv = nn.Linear(embed_dim, 3 * embed_dim, bias=bias)
        self.out_proj = nn.Linear(embed_dim, embed_dim, bias=bias)
        self.ffn = _ffn(embed_dim)

    def forward(self, x, encoding):
        # The 3*dim projection is laid out (heads, head_dim, 3): q, k, v interleaved per channel.
        qkv = self.Wqkv(x).unflatten(-1, (self.num_heads, -1, 3)).transpose(1, 2)
        q, k, v = qkv[..., 0], qkv[..., 1], qkv[..., 2]
        q = apply_cached_rotary_emb(encoding, q)
        k = apply_cached_rotary_emb(encoding, k)
        context = attention(q, k, v)
        message = self.out_proj(context.transpose(1, 2).flatten(start_dim=-2))
        return x + self.ffn(torch.cat([x, message], -1))


class CrossBlock(nn.Module):
    def __init__(self, embed_dim: int, num_heads: int, bias: bool = True):
        super().__init__()
        self.heads = num_heads
        dim_head = embed_dim // num_heads
        self.scale = dim_head**-0.5
        self.to_qk = nn.Linear(embed_dim, embed_dim, bias=bias)
        self.to_v = nn.Linear(embed_dim, embed_dim, bias=bias)
        self.to_out = nn.Linear(embed_dim, embed_dim, bias=bias)
        self.ffn = _ffn(embed_dim)

    def forward(self, x0, x1):
        def heads(t):
            return t.unflatten(-1, (self.heads, -1)).transpose(1, 2)

        qk0, qk1 = heads(self.to_qk(x0)), heads(self.to_qk(x1))
        v0, v1 = heads(self.to_v(x0)), heads(self.to_v(x1))
        qk0, qk1 = qk0 * self.scale**0.5, qk1 * self.scale**0.5
        sim = torch.einsum("bhid,bhjd->bhij", qk0, qk1)
        attn01 = F.softmax(sim, dim=-1)
        attn10 = F.softmax(sim.transpose(-2, -1).contiguous(), dim=-1)
        m0 = torch.einsum("bhij,bhjd->bhid", attn01, v1)
        m1 = torch.einsum("bhji,bhjd->bhid", attn10.transpose(-2, -1), v0)
        m0 = self.to_out(m0.transpose(1, 2).flatten(start_dim=-2))
        m1 = self.to_out(m1.transpose(1, 2).flatten(start_dim=-2))
        x0 = x0 + self.ffn(torch.cat([x0, m0], -1))
        x1 = x1 + self.ffn(torch.cat([x1, m1], -1))
        return x0, x1


class TransformerLayer(nn.Module):
    def __init__(self, embed_dim: int, num_heads: int):
        super().__init__()
        self.self_attn = SelfBlock(embed_dim, num_heads)
        self.cross_attn = CrossBlock(embed_dim, num_heads)

    def forward(self, desc0, desc1, encoding0, encoding1):
        desc0 = self.self_attn(desc0, encoding0)
        desc1 = self.self_attn(desc1, encoding1)
        return self.cross_attn(desc0, desc1)


def sigmoid_log_double_softmax(sim, z0, z1):
    """Log-assignment [B,M+1,N+1]: dual log-softmax plus log matchability, dustbins last."""
    b, m, n = sim.shape
    certainties = F.logsigmoid(z0) + F.logsigmoid(z1).transpose(1, 2)
    scores0 = F.log_softmax(sim, 2)
    scores1 = F.log_softmax(sim.transpose(-1, -2).contiguous(), 2).transpose(-1, -2)
    scores = sim.new_full((b, m + 1, n + 1), 0)
    scores[:, :m, :n] = scores0 + scores1 + certainties
    scores[:, :-1, -1] = F.logsigmoid(-z0.squeeze(-1))
    scores[:, -1, :-1] = F.logsigmoid(-z1.squeeze(-1))
    return scores


class MatchAssignment(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.dim = dim
        self.matchability = nn.Linear(dim, 1, bias=True)
        self.final_proj = nn.Linear(dim, dim, bias=True)

    def forward(self, desc0, desc1):
        mdesc0, mdesc1 = self.final_proj(desc0), self.final_proj(desc1)
        d = mdesc0.shape[-1]
        mdesc0, mdesc1 = mdesc0 / d**0.25, mdesc1 / d**0.25
        sim = torch.einsum("bmd,bnd->bmn", mdesc0, mdesc1)
        z0 = self.matchability(desc0)
        z1 = self.matchability(desc1)
        return sigmoid_log_double_softmax(sim, z0, z1), sim

    def get_matchability(self, desc):
        return torch.sigmoid(self.matchability(desc)).squeeze(-1)


def filter_matches(scores: torch.Tensor, th: float):
    """Mutual nearest neighbours of the assignment above `th` (official semantics)."""
    max0, max1 = scores[:, :-1, :-1].max(2), scores[:, :-1, :-1].max(1)
    m0, m1 = max0.indices, max1.indices
    indices0 = torch.arange(m0.shape[1], device=m0.device)[None]
    indices1 = torch.arange(m1.shape[1], device=m1.device)[None]
    mutual0 = indices0 == m1.gather(1, m0)
    mutual1 = indices1 == m0.gather(1, m1)
    max0_exp = max0.values.exp()
    zero = max0_exp.new_tensor(0)
    mscores0 = torch.where(mutual0, max0_exp, zero)
    mscores1 = torch.where(mutual1, mscores0.gather(1, m1), zero)
    valid0 = mutual0 & (mscores0 > th)
    valid1 = mutual1 & valid0.gather(1, m1)
    m0 = torch.where(valid0, m0, -1)
    m1 = torch.where(valid1, m1, -1)
    return m0, m1, mscores0, mscores1


def rename_official_keys(state_dict: Dict[str, torch.Tensor], n_layers: int) -> Dict[str, torch.Tensor]:
    """Maps the released checkpoint's `self_attn.{i}` / `cross_attn.{i}` to `transformers.{i}.*`."""
    out = dict(state_dict)
    for i in range(n_layers):
        for old, new in ((f"self_attn.{i}.", f"transformers.{i}.self_attn."),
                         (f"cross_attn.{i}.", f"transformers.{i}.cross_attn.")):
            out = {(new + k[len(old):] if k.startswith(old) else k): v for k, v in out.items()}
    return out


class LightGlue(nn.Module):
    """LightGlue(input_dim=256, descriptor_dim=256, n_layers=9, num_heads=4, filter_threshold=0.1,
    depth_confidence=0.95, width_confidence=0.99, pruning_min_keypoints=-1).

    depth_confidence / width_confidence <= 0 disable early exit / pruning (as officially: -1).
    """

    def __init__(self, input_dim: int = 256, descriptor_dim: int = 256, n_layers: int = 9, num_heads: int = 4,
                 filter_threshold: float = 0.1, depth_confidence: float = 0.95, width_confidence: float = 0.99,
                 pruning_min_keypoints: int = -1):
        super().__init__()
        self.input_dim = input_dim
        self.descriptor_dim = descriptor_dim
        self.n_layers = n_layers
        self.num_heads = num_heads
        self.filter_threshold = filter_threshold
        self.depth_confidence = depth_confidence
        self.width_confidence = width_confidence
        self.pruning_min_keypoints = pruning_min_keypoints
        if input_dim != descriptor_dim:
            self.input_proj = nn.Linear(input_dim, descriptor_dim, bias=True)
        else:
            self.input_proj = nn.Identity()
        head_dim = descriptor_dim // num_heads
        self.posenc = LearnableFourierPositionalEncoding(2, head_dim, head_dim)
        self.transformers = nn.ModuleList([TransformerLayer(descriptor_dim, num_heads) for _ in range(n_layers)])
        self.log_assignment = nn.ModuleList([MatchAssignment(descriptor_dim) for _ in range(n_layers)])
        self.token_confidence = nn.ModuleList([TokenConfidence(descriptor_dim) for _ in range(n_layers - 1)])

    def confidence_threshold(self, layer_index: int) -> float:
        threshold = 0.8 + 0.1 * math.exp(-4.0 * layer_index / self.n_layers)
        return min(max(threshold, 0.0), 1.0)

    def get_pruning_mask(self, confidences, scores, layer_index: int):
        keep = scores > (1 - self.width_confidence)
        if confidences is not None:  # low-confidence points are never pruned
            keep |= confidences <= self.confidence_threshold(layer_index)
        return keep

    def check_if_stop(self, confidences0, confidences1, layer_index: int, num_points: int) -> bool:
        confidences = torch.cat([confidences0, confidences1], -1)
        threshold = self.confidence_threshold(layer_index)
        ratio_confident = 1.0 - (confidences < threshold).float().sum() / num_points
        return bool(ratio_confident > self.depth_confidence)

    def forward_all_layers(self, kpts0, desc0, size0, kpts1, desc1, size1) -> List[torch.Tensor]:
        """Training: batched, full depth and width; the log-assignment after every layer."""
        desc0, desc1 = self.input_proj(desc0), self.input_proj(desc1)
        enc0 = self.posenc(normalize_keypoints(kpts0, size0))
        enc1 = self.posenc(normalize_keypoints(kpts1, size1))
        out = []
        for i in range(self.n_layers):
            desc0, desc1 = self.transformers[i](desc0, desc1, enc0, enc1)
            out.append(self.log_assignment[i](desc0, desc1)[0])
        return out

    @torch.no_grad()
    def forward(self, kpts0, desc0, size0, kpts1, desc1, size1) -> Dict[str, torch.Tensor]:
        """Inference for one pair (batch 1). kpts [1,N,2] pixels, desc [1,N,input_dim], size (w,h).

        Returns matches [K,2] (indices into the inputs), scores [K], matches0 [M] (-1 unmatched),
        matching_scores0 [M], stop_layer (1-based), and the final log-assignment over the points
        that survived pruning (`log_assignment`, with `kept0`/`kept1` their input indices).
        """
        size0 = torch.as_tensor(size0, dtype=kpts0.dtype)[None]
        size1 = torch.as_tensor(size1, dtype=kpts1.dtype)[None]
        m, n = kpts0.shape[1], kpts1.shape[1]
        desc0, desc1 = self.input_proj(desc0), self.input_proj(desc1)
        encoding0 = self.posenc(normalize_keypoints(kpts0, size0))
        encoding1 = self.posenc(normalize_keypoints(kpts1, size1))
        do_early_stop = self.depth_confidence > 0
        do_point_pruning = self.width_confidence > 0
        ind0 = torch.arange(m)[None]
        ind1 = torch.arange(n)[None]
        token0 = token1 = None
        i = 0
        for i in range(self.n_layers):
            if desc0.shape[1] == 0 or desc1.shape[1] == 0:
                break
            desc0, desc1 = self.transformers[i](desc0, desc1, encoding0, encoding1)
            if i == self.n_layers - 1:
                continue
            if do_early_stop:
                token0, token1 = self.token_confidence[i](desc0, desc1)
                if self.check_if_stop(token0, token1, i, m + n):
                    break
            if do_point_pruning and desc0.shape[-2] > self.pruning_min_keypoints:
                scores0 = self.log_assignment[i].get_matchability(desc0)
                keep0 = torch.where(self.get_pruning_mask(token0, scores0, i))[1]
                ind0 = ind0.index_select(1, keep0)
                desc0 = desc0.index_select(1, keep0)
                encoding0 = encoding0.index_select(-2, keep0)
            if do_point_pruning and desc1.shape[-2] > self.pruning_min_keypoints:
                scores1 = self.log_assignment[i].get_matchability(desc1)
                keep1 = torch.where(self.get_pruning_mask(token1, scores1, i))[1]
                ind1 = ind1.index_select(1, keep1)
                desc1 = desc1.index_select(1, keep1)
                encoding1 = encoding1.index_select(-2, keep1)
        if desc0.shape[1] == 0 or desc1.shape[1] == 0:
            empty = torch.zeros(0, dtype=torch.long)
            return {"matches": torch.zeros(0, 2, dtype=torch.long), "scores": torch.zeros(0),
                    "matches0": torch.full((m,), -1, dtype=torch.long), "matching_scores0": torch.zeros(m),
                    "stop_layer": i + 1, "log_assignment": torch.zeros(0, 0), "kept0": empty, "kept1": empty}
        scores, _ = self.log_assignment[i](desc0, desc1)
        m0, _, mscores0, _ = filter_matches(scores, self.filter_threshold)
        valid = m0[0] > -1
        idx0 = ind0[0, torch.where(valid)[0]]
        idx1 = ind1[0, m0[0][valid]]
        matches0 = torch.full((m,), -1, dtype=torch.long)
        matches0[idx0] = idx1
        matching_scores0 = torch.zeros(m)
        matching_scores0[idx0] = mscores0[0][valid]
        return {"matches": torch.stack([idx0, idx1], -1), "scores": mscores0[0][valid], "matches0": matches0,
                "matching_scores0": matching_scores0, "stop_layer": i + 1, "log_assignment": scores[0],
                "kept0": ind0[0], "kept1": ind1[0]}
