"""SuperPoint with batch normalisation after every encoder conv, for training only.

Why (round 3, models/MODEL_CARD.md): the official SuperPoint has no normalisation layers. When
round 2 let the encoder learn, the weights moved only 10-20 % in norm but in directions that raise
the gain of every conv layer, so activations grew layer after layer (conv4b 10 -> 330, logits
12 -> 2200) and training diverged. Batch normalisation during training removes that degree of
freedom (each layer's output scale is set by its BN, not by the product of the gains before it).

At export the BN layers are folded into the conv weights and biases (`fold`): in eval mode a BN is
the per-channel affine map y = gamma * (x - mean) / sqrt(var + eps) + beta, so conv followed by BN
is again one conv. The shipped model is the official architecture and the C++ engine is
unchanged.

Initialisation (`calibrate`): each BN starts as the identity of the unnormalised network on a
calibration batch (gamma = sqrt(var + eps), beta = mean of that layer's pre-activation over the
batch, the same values as running statistics), so training starts from MagicPoint's behaviour
instead of from a re-scaled network.
"""

from typing import Dict, Iterable

import torch
import torch.nn.functional as F
from torch import nn

import supervins_models as sm

ENCODER_CONVS = ("conv1a", "conv1b", "conv2a", "conv2b", "conv3a", "conv3b", "conv4a", "conv4b")
# After each of these convs the encoder pools (the official forward).
POOL_AFTER = ("conv1b", "conv2b", "conv3b")
BN_PREFIX = "bn_"


class BatchNormSuperPoint(nn.Module):
    """A SuperPoint (`self.net`, official parameter names) plus one BatchNorm2d per encoder conv.

    state_dict() keys: `net.<official name>` and `bn_<conv>.<weight|bias|running_mean|...>`.
    """

    def __init__(self, net: sm.SuperPoint, momentum: float = 0.05):
        super().__init__()
        self.net = net
        for name in ENCODER_CONVS:
            conv = getattr(net, name)
            # BN computes its statistics in fp32 even when the conv ran under bf16 autocast
            # (torch 1.13's CPU autocast has no batch_norm rule: a bf16 input with fp32 weights fails).
            setattr(self, BN_PREFIX + name, nn.BatchNorm2d(conv.out_channels, momentum=momentum))

    def encoder_convs(self) -> Iterable[str]:
        return ENCODER_CONVS

    def forward_heads(self, image: torch.Tensor, record: Dict[str, torch.Tensor] = None) -> Dict[str, torch.Tensor]:
        """Like SuperPoint.forward_heads, with BN after every encoder conv. `record`, when given,
        receives each encoder layer's output scale (RMS after the ReLU) and the logits' RMS: the
        activation-growth diagnostic of round 2's divergence."""
        net = self.net
        x = image
        for name in ENCODER_CONVS:
            x = getattr(net, name)(x)
            x = getattr(self, BN_PREFIX + name)(x.float())
            x = F.relu(x)
            if record is not None:
                record[name] = x.detach().float().pow(2).mean().sqrt()
            if name in POOL_AFTER:
                x = F.max_pool2d(x, 2, 2)
        logits = net.convPb(F.relu(net.convPa(x)))
        descriptors = net.convDb(F.relu(net.convDa(x)))
        if record is not None:
            record["logits"] = logits.detach().float().pow(2).mean().sqrt()
        return {"logits": logits, "descriptors_raw": descriptors}

    @torch.no_grad()
    def calibrate(self, images: torch.Tensor) -> None:
        """Makes every BN the identity of the unnormalised network on `images` (see module doc)."""
        net = self.net
        x = images.float()
        for name in ENCODER_CONVS:
            x = getattr(net, name)(x)
            bn = getattr(self, BN_PREFIX + name)
            mean = x.mean(dim=(0, 2, 3))
            var = x.var(dim=(0, 2, 3), unbiased=False)
            bn.running_mean.copy_(mean)
            bn.running_var.copy_(var)
            bn.weight.copy_(torch.sqrt(var + bn.eps))
            bn.bias.copy_(mean)
            x = F.relu(x)  # identity BN: the next layer sees exactly the unnormalised activations
            if name in POOL_AFTER:
                x = F.max_pool2d(x, 2, 2)


def has_batchnorm(state: Dict[str, torch.Tensor]) -> bool:
    return any(k.startswith(BN_PREFIX) for k in state)


@torch.no_grad()
def fold(state: Dict[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
    """BatchNormSuperPoint state dict -> official SuperPoint state dict with each eval-mode BN
    folded into its conv: W' = W * s, b' = (b - mean) * s + beta, s = gamma / sqrt(var + eps)."""
    out = {k[len("net."):]: v.clone() for k, v in state.items() if k.startswith("net.")}
    eps = nn.BatchNorm2d(1).eps
    for name in ENCODER_CONVS:
        p = BN_PREFIX + name + "."
        s = state[p + "weight"] / torch.sqrt(state[p + "running_var"] + eps)
        out[name + ".weight"] = out[name + ".weight"] * s[:, None, None, None]
        out[name + ".bias"] = (out[name + ".bias"] - state[p + "running_mean"]) * s + state[p + "bias"]
    return out


@torch.no_grad()
def check_fold(bn_model: "BatchNormSuperPoint", folded: sm.SuperPoint, images: torch.Tensor,
               tol: float = 1e-5) -> float:
    """Largest difference, relative to the output's scale, between the BN model in eval mode and
    the folded model (fp32) on `images`; raises when it exceeds `tol`. Folding is exact algebra,
    so the only difference is fp32 rounding (~1e-7 relative per layer)."""
    was_training = bn_model.training
    bn_model.eval()
    a = bn_model.forward_heads(images.float())
    b = folded.forward_heads(images.float())
    bn_model.train(was_training)
    worst = 0.0
    for key in ("logits", "descriptors_raw"):
        scale = a[key].abs().max().clamp(min=1e-12)
        worst = max(worst, float((a[key] - b[key]).abs().max() / scale))
    if worst > tol:
        raise RuntimeError(f"BN folding mismatch: relative difference {worst:.3g} > {tol}")
    return worst
