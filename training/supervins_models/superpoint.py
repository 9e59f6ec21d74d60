"""SuperPoint (DeTone et al., 2018): the official architecture, parameterised by channel widths.

State-dict keys are those of Magic Leap's `superpoint_v1.pth` (conv1a ... convDb), so the official
weights load unchanged, and the C++ engine (src/supervins/nn/superpoint.*) reads the same names.
Post-processing follows the LightGlue repository's SuperPoint (softmax over 65 channels, dustbin
dropped, pixel shuffle, max-pool NMS, border removal, threshold, top-k, bilinear descriptor
sampling with L2 normalisation), with two documented choices of ours:

* Images whose sides are not multiples of 8 are padded on the bottom/right by edge replication
  to the next multiple of 8 (the official code silently drops the last rows/columns); keypoints
  are only kept inside the real image, and border removal is relative to the real image.
* Keypoints are returned sorted by descending score (ties: raster order), with or without top-k,
  so that outputs are comparable element by element. The official code returns raster order
  without top-k; it is the same set.
* Optional sub-pixel refinement after NMS (`subpixel`: "none", the default, keeps the official
  integer pixels): "quadratic" fits a least-squares quadratic to the dense (pre-NMS)
  probabilities in the `subpixel_window` x `subpixel_window` window around each peak and takes its
  maximum, clamped to the window (`refine_subpixel`); "corner" runs cv2.cornerSubPix on the input
  image in that window (`corner_subpixel`). The descriptor is sampled at the refined position; the
  score stays the peak's. The C++ engine does the same (SuperPointConfig::subpixel).
"""

from dataclasses import dataclass
from typing import Dict, Optional, Sequence

import torch
import torch.nn.functional as F
from torch import nn


@dataclass
class SuperPointConfig:
    # Encoder widths (c1..c4), head width (c5) and descriptor dimension. Official: 64,64,128,128,256,256.
    widths: Sequence[int] = (64, 64, 128, 128, 256)
    descriptor_dim: int = 256
    nms_radius: int = 4  # suppression half-window in pixels (window 2r+1)
    keypoint_threshold: float = 0.0005  # minimum detector probability
    remove_borders: int = 4  # discard keypoints this close (pixels) to the image border
    max_keypoints: int = -1  # top-k by score; -1 keeps all
    subpixel: str = "none"  # "none", "quadratic" (score map) or "corner" (cv2.cornerSubPix on the image)
    subpixel_window: int = 5  # odd window side in [3, 15]


def simple_nms(scores: torch.Tensor, radius: int) -> torch.Tensor:
    """Max-pool non-maximum suppression of LightGlue's SuperPoint (two refinement rounds)."""

    def max_pool(x):
        return F.max_pool2d(x, kernel_size=radius * 2 + 1, stride=1, padding=radius)

    zeros = torch.zeros_like(scores)
    max_mask = scores == max_pool(scores)
    for _ in range(2):
        supp_mask = max_pool(max_mask.float()) > 0
        supp_scores = torch.where(supp_mask, zeros, scores)
        new_max_mask = supp_scores == max_pool(supp_scores)
        max_mask = max_mask | (new_max_mask & (~supp_mask))
    return torch.where(max_mask, scores, zeros)


SUBPIXEL_METHODS = ("none", "quadratic", "corner")
# cv2.cornerSubPix's stopping rule; the C++ engine uses the same (kCornerCriteria).
CORNER_CRITERIA = (3, 30, 1e-3)  # cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS


def corner_subpixel(image, keypoints: torch.Tensor, window: int) -> torch.Tensor:
    """cv2.cornerSubPix of `keypoints` [N,2] on `image` (float32 numpy [H,W] in [0,1], the network's
    input) with a window x window search window; a point that leaves the window is reset by
    OpenCV to where it started."""
    import cv2
    if keypoints.shape[0] == 0:
        return keypoints.clone()
    r = window // 2
    pts = keypoints.numpy().astype("float32").reshape(-1, 1, 2).copy()
    cv2.cornerSubPix(image, pts, (r, r), (-1, -1), CORNER_CRITERIA)
    return torch.from_numpy(pts.reshape(-1, 2))


def refine_subpixel(scores: torch.Tensor, keypoints: torch.Tensor, window: int) -> torch.Tensor:
    """Sub-pixel keypoints [N,2] (x, y) from integer NMS peaks `keypoints` [N,2] on the dense
    probabilities `scores` [H,W]: the least-squares quadratic f = a + b x + c y + d x^2 + e xy + g y^2
    over the window x window neighbourhood (pixels outside the image repeat the edge), whose
    maximum -H^-1 (b, c) is the offset when the fit is a maximum (H negative definite); otherwise the
    peak stays. The offset is clamped to the window (|dx|, |dy| <= window // 2).

    On a symmetric grid the monomials separate, so every coefficient is one weighted sum (the same
    closed form as the C++ engine, src/supervins/nn/superpoint.cpp): b = sum(x f) / sum(x^2),
    e = sum(xy f) / sum(x^2 y^2), d = sum((x^2 - m) f) / sum((x^2 - m)^2) with m the mean of x^2.
    """
    if window < 3 or window > 15 or window % 2 == 0:
        raise ValueError("subpixel window must be odd and in [3, 15]")
    r = window // 2
    n = keypoints.shape[0]
    if n == 0:
        return keypoints.clone()
    h, w = scores.shape
    off = torch.arange(-r, r + 1)
    xi = keypoints[:, 0].long()
    yi = keypoints[:, 1].long()
    xs = (xi[:, None] + off[None]).clamp(0, w - 1)  # [N, window]
    ys = (yi[:, None] + off[None]).clamp(0, h - 1)
    patch = scores[ys[:, :, None], xs[:, None, :]].double()  # [N, window(y), window(x)]
    gy, gx = torch.meshgrid(off.double(), off.double(), indexing="ij")
    m = (off.double() ** 2).mean()
    sx2 = (gx * gx).sum()
    sx2y2 = (gx * gx * gy * gy).sum()
    sq = ((gx * gx - m) ** 2).sum()
    b = (patch * gx).sum((1, 2)) / sx2
    c = (patch * gy).sum((1, 2)) / sx2
    e = (patch * gx * gy).sum((1, 2)) / sx2y2
    d = (patch * (gx * gx - m)).sum((1, 2)) / sq
    g = (patch * (gy * gy - m)).sum((1, 2)) / sq
    # Hessian [[2d, e], [e, 2g]]; a maximum needs 2d < 0 and det > 0.
    det = 4 * d * g - e * e
    ok = (d < 0) & (det > 0)
    safe = torch.where(ok, det, torch.ones_like(det))
    dx = -(2 * g * b - e * c) / safe
    dy = -(2 * d * c - e * b) / safe
    dx = torch.where(ok, dx, torch.zeros_like(dx)).clamp(-r, r)
    dy = torch.where(ok, dy, torch.zeros_like(dy)).clamp(-r, r)
    return torch.stack([xi.double() + dx, yi.double() + dy], -1).float()


def sample_descriptors(keypoints: torch.Tensor, descriptors: torch.Tensor, s: int = 8) -> torch.Tensor:
    """Bilinear descriptor interpolation at pixel keypoints [N,2] from a dense map [C,h,w] -> [N,C]."""
    c, h, w = descriptors.shape
    kp = keypoints - s / 2 + 0.5
    kp = kp / torch.tensor([(w * s - s / 2 - 0.5), (h * s - s / 2 - 0.5)]).to(kp)
    kp = kp * 2 - 1
    out = F.grid_sample(descriptors[None], kp.view(1, 1, -1, 2), mode="bilinear", align_corners=True)
    out = F.normalize(out.reshape(c, -1), p=2, dim=0)
    return out.t().contiguous()


class SuperPoint(nn.Module):
    """SuperPoint with configurable widths.

    SuperPoint(widths=(64, 64, 128, 128, 256), descriptor_dim=256, nms_radius=4,
               keypoint_threshold=0.0005, remove_borders=4, max_keypoints=-1, subpixel="none",
               subpixel_window=5)
    """

    def __init__(self, widths: Sequence[int] = (64, 64, 128, 128, 256), descriptor_dim: int = 256,
                 nms_radius: int = 4, keypoint_threshold: float = 0.0005, remove_borders: int = 4,
                 max_keypoints: int = -1, subpixel: str = "none", subpixel_window: int = 5):
        super().__init__()
        if len(widths) != 5:
            raise ValueError("widths must be (c1, c2, c3, c4, c5)")
        self.config = SuperPointConfig(tuple(widths), descriptor_dim, nms_radius, keypoint_threshold,
                                       remove_borders, max_keypoints, subpixel, subpixel_window)
        if subpixel not in SUBPIXEL_METHODS:
            raise ValueError(f"subpixel must be one of {SUBPIXEL_METHODS}, found {subpixel!r}")
        if subpixel != "none" and (subpixel_window < 3 or subpixel_window > 15 or subpixel_window % 2 == 0):
            raise ValueError(f"subpixel_window must be odd and in [3, 15], found {subpixel_window}")
        c1, c2, c3, c4, c5 = widths
        self.relu = nn.ReLU(inplace=True)
        self.pool = nn.MaxPool2d(kernel_size=2, stride=2)
        self.conv1a = nn.Conv2d(1, c1, kernel_size=3, stride=1, padding=1)
        self.conv1b = nn.Conv2d(c1, c1, kernel_size=3, stride=1, padding=1)
        self.conv2a = nn.Conv2d(c1, c2, kernel_size=3, stride=1, padding=1)
        self.conv2b = nn.Conv2d(c2, c2, kernel_size=3, stride=1, padding=1)
        self.conv3a = nn.Conv2d(c2, c3, kernel_size=3, stride=1, padding=1)
        self.conv3b = nn.Conv2d(c3, c3, kernel_size=3, stride=1, padding=1)
        self.conv4a = nn.Conv2d(c3, c4, kernel_size=3, stride=1, padding=1)
        self.conv4b = nn.Conv2d(c4, c4, kernel_size=3, stride=1, padding=1)
        self.convPa = nn.Conv2d(c4, c5, kernel_size=3, stride=1, padding=1)
        self.convPb = nn.Conv2d(c5, 65, kernel_size=1, stride=1, padding=0)
        self.convDa = nn.Conv2d(c4, c5, kernel_size=3, stride=1, padding=1)
        self.convDb = nn.Conv2d(c5, descriptor_dim, kernel_size=1, stride=1, padding=0)

    @staticmethod
    def pad_to_multiple_of_8(image: torch.Tensor) -> torch.Tensor:
        h, w = image.shape[-2:]
        ph, pw = (-h) % 8, (-w) % 8
        if ph == 0 and pw == 0:
            return image
        return F.pad(image, (0, pw, 0, ph), mode="replicate")

    def forward_heads(self, image: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Raw heads for training. image [B,1,H,W] in [0,1], H and W multiples of 8.

        Returns logits [B,65,H/8,W/8] and the raw (unnormalised) descriptor map [B,D,H/8,W/8].
        """
        x = self.relu(self.conv1a(image))
        x = self.relu(self.conv1b(x))
        x = self.pool(x)
        x = self.relu(self.conv2a(x))
        x = self.relu(self.conv2b(x))
        x = self.pool(x)
        x = self.relu(self.conv3a(x))
        x = self.relu(self.conv3b(x))
        x = self.pool(x)
        x = self.relu(self.conv4a(x))
        x = self.relu(self.conv4b(x))
        logits = self.convPb(self.relu(self.convPa(x)))
        descriptors = self.convDb(self.relu(self.convDa(x)))
        return {"logits": logits, "descriptors_raw": descriptors}

    @staticmethod
    def logits_to_scores(logits: torch.Tensor) -> torch.Tensor:
        """Softmax over 65 channels, dustbin dropped, pixel shuffle: [B,65,h,w] -> [B,8h,8w]."""
        b, _, h, w = logits.shape
        scores = F.softmax(logits, 1)[:, :-1]
        scores = scores.permute(0, 2, 3, 1).reshape(b, h, w, 8, 8)
        return scores.permute(0, 1, 3, 2, 4).reshape(b, h * 8, w * 8)

    @torch.no_grad()
    def forward(self, image: torch.Tensor) -> Dict[str, list]:
        """Inference on image [B,1,H,W] in [0,1], any H, W.

        Returns per image: keypoints [N,2] (x, y pixels), scores [N], descriptors [N,D], and the
        dense maps (`dense_scores` [H,W] after softmax, before NMS; `dense_descriptors` [D,h,w]
        L2-normalised) used by the parity tests.
        """
        cfg = self.config
        height, width = image.shape[-2:]
        heads = self.forward_heads(self.pad_to_multiple_of_8(image))
        dense = self.logits_to_scores(heads["logits"])
        descriptors = F.normalize(heads["descriptors_raw"], p=2, dim=1)
        out = {"keypoints": [], "scores": [], "descriptors": [], "dense_scores": [], "dense_descriptors": []}
        for b in range(image.shape[0]):
            scores = simple_nms(dense[b:b + 1], cfg.nms_radius)[0][:height, :width].clone()
            if cfg.remove_borders > 0:
                pad = cfg.remove_borders
                scores[:pad] = -1
                scores[:, :pad] = -1
                scores[-pad:] = -1
                scores[:, -pad:] = -1
            ys, xs = torch.where(scores > cfg.keypoint_threshold)
            s = scores[ys, xs]
            order = torch.sort(s, descending=True, stable=True).indices
            if cfg.max_keypoints >= 0:
                order = order[:cfg.max_keypoints]
            kpts = torch.stack([xs[order], ys[order]], -1).float()
            if cfg.subpixel == "quadratic":
                kpts = refine_subpixel(dense[b][:height, :width], kpts, cfg.subpixel_window)
            elif cfg.subpixel == "corner":
                kpts = corner_subpixel(image[b, 0].contiguous().numpy(), kpts, cfg.subpixel_window)
            out["keypoints"].append(kpts)
            out["scores"].append(s[order])
            out["descriptors"].append(sample_descriptors(kpts, descriptors[b], 8))
            out["dense_scores"].append(dense[b][:height, :width])
            out["dense_descriptors"].append(descriptors[b])
        return out
