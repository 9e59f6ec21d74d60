"""XFeat (Potje et al., CVPR 2024): backbone and sparse detect-and-describe, our own code.

Module names follow verlab/accelerated_features (`skip1`, `block1`..`block5`, `block_fusion`,
`heatmap_head`, `keypoint_head`; each BasicLayer is `layer.0` conv, `layer.1` BatchNorm without
affine, `layer.2` ReLU). Weights exported to ONNX have the BatchNorm folded into the conv, which
gives a conv *with* bias and no `layer.1` entries: pass `folded_batchnorm=True` for those (this is
what `training/onnx_to_safetensors.py` writes for the third-party XFeat ONNX files).

`detect_and_compute` follows the official `XFeat.detectAndCompute` step by step, including its
sampling conventions (grid normalised with (W-1, H-1) but sampled with align_corners=False).
"""

from typing import Dict

import torch
import torch.nn.functional as F
from torch import nn


class BasicLayer(nn.Module):
    def __init__(self, in_channels, out_channels, kernel_size=3, stride=1, padding=1, folded_batchnorm=False):
        super().__init__()
        layers = [nn.Conv2d(in_channels, out_channels, kernel_size, padding=padding, stride=stride,
                            bias=folded_batchnorm)]
        layers.append(nn.Identity() if folded_batchnorm else nn.BatchNorm2d(out_channels, affine=False))
        layers.append(nn.ReLU(inplace=True))
        self.layer = nn.Sequential(*layers)

    def forward(self, x):
        return self.layer(x)


class XFeatModel(nn.Module):
    """XFeatModel(folded_batchnorm=False): the official fixed-size backbone (64-d descriptors)."""

    def __init__(self, folded_batchnorm: bool = False):
        super().__init__()

        def L(*args, **kwargs):
            return BasicLayer(*args, folded_batchnorm=folded_batchnorm, **kwargs)

        self.norm = nn.InstanceNorm2d(1)
        self.skip1 = nn.Sequential(nn.AvgPool2d(4, stride=4), nn.Conv2d(1, 24, 1, stride=1, padding=0))
        self.block1 = nn.Sequential(L(1, 4, stride=1), L(4, 8, stride=2), L(8, 8, stride=1), L(8, 24, stride=2))
        self.block2 = nn.Sequential(L(24, 24, stride=1), L(24, 24, stride=1))
        self.block3 = nn.Sequential(L(24, 64, stride=2), L(64, 64, stride=1), L(64, 64, 1, padding=0))
        self.block4 = nn.Sequential(L(64, 64, stride=2), L(64, 64, stride=1), L(64, 64, stride=1))
        self.block5 = nn.Sequential(L(64, 128, stride=2), L(128, 128, stride=1), L(128, 128, stride=1),
                                    L(128, 64, 1, padding=0))
        self.block_fusion = nn.Sequential(L(64, 64, stride=1), L(64, 64, stride=1), nn.Conv2d(64, 64, 1, padding=0))
        self.heatmap_head = nn.Sequential(L(64, 64, 1, padding=0), L(64, 64, 1, padding=0), nn.Conv2d(64, 1, 1),
                                          nn.Sigmoid())
        self.keypoint_head = nn.Sequential(L(64, 64, 1, padding=0), L(64, 64, 1, padding=0),
                                           L(64, 64, 1, padding=0), nn.Conv2d(64, 65, 1))

    @staticmethod
    def unfold2d(x, ws=8):
        """[B,C,H,W] -> [B,C*ws*ws,H/ws,W/ws], channel = c*ws*ws + dy*ws + dx."""
        b, c, h, w = x.shape
        x = x.unfold(2, ws, ws).unfold(3, ws, ws).reshape(b, c, h // ws, w // ws, ws**2)
        return x.permute(0, 1, 4, 2, 3).reshape(b, -1, h // ws, w // ws)

    def forward(self, x):
        """x [B,C,H,W], H and W multiples of 32 -> feats [B,64,H/8,W/8], logits [B,65,..], heatmap [B,1,..]."""
        with torch.no_grad():
            x = x.mean(dim=1, keepdim=True)
            x = self.norm(x)
        x1 = self.block1(x)
        x2 = self.block2(x1 + self.skip1(x))
        x3 = self.block3(x2)
        x4 = self.block4(x3)
        x5 = self.block5(x4)
        x4 = F.interpolate(x4, (x3.shape[-2], x3.shape[-1]), mode="bilinear")
        x5 = F.interpolate(x5, (x3.shape[-2], x3.shape[-1]), mode="bilinear")
        feats = self.block_fusion(x3 + x4 + x5)
        heatmap = self.heatmap_head(feats)
        keypoints = self.keypoint_head(self.unfold2d(x, ws=8))
        return feats, keypoints, heatmap


def _sample(x, pos, h, w, mode):
    """Official InterpolateSparse2d: x [1,C,h',w'] at pixel positions pos [N,2] of an h x w image."""
    grid = 2.0 * (pos / torch.tensor([w - 1, h - 1], dtype=pos.dtype)) - 1.0
    out = F.grid_sample(x, grid[None, :, None, :].to(x.dtype), mode=mode, align_corners=False)
    return out[0, :, :, 0].t()


@torch.no_grad()
def detect_and_compute(model: XFeatModel, image: torch.Tensor, top_k: int = 4096,
                       detection_threshold: float = 0.05) -> Dict[str, torch.Tensor]:
    """image [1,C,H,W] (any range; instance-normalised inside). Returns keypoints [N,2] (x, y in the
    input image's pixels), scores [N] (descending), descriptors [N,64] (L2-normalised)."""
    H, W = image.shape[-2:]
    h32, w32 = (H // 32) * 32, (W // 32) * 32
    rh, rw = H / h32, W / w32
    x = F.interpolate(image, (h32, w32), mode="bilinear", align_corners=False) if (h32, w32) != (H, W) else image
    feats, logits, heatmap = model(x)
    feats = F.normalize(feats, dim=1)
    scores_full = F.softmax(logits, 1)[:, :64]
    b, _, hc, wc = scores_full.shape
    k1h = scores_full.permute(0, 2, 3, 1).reshape(b, hc, wc, 8, 8).permute(0, 1, 3, 2, 4).reshape(b, 1, hc * 8, wc * 8)
    local_max = F.max_pool2d(k1h, kernel_size=5, stride=1, padding=2)
    pos = (k1h == local_max) & (k1h > detection_threshold)
    mkpts = pos[0, 0].nonzero().flip(-1)  # (x, y), raster order
    kf = mkpts.float()
    scores = (_sample(k1h, kf, h32, w32, "nearest") * _sample(heatmap, kf, h32, w32, "bilinear"))[:, 0]
    scores[torch.all(mkpts == 0, dim=-1)] = -1
    order = torch.sort(-scores, stable=True).indices[:top_k]
    kf = kf[order]
    scores = scores[order]
    desc = F.normalize(_sample(feats, kf, h32, w32, "bicubic"), dim=-1)
    valid = scores > 0
    kpts = kf * torch.tensor([rw, rh])
    return {"keypoints": kpts[valid], "scores": scores[valid], "descriptors": desc[valid],
            "feats": feats[0], "logits": logits[0], "heatmap": heatmap[0, 0]}
