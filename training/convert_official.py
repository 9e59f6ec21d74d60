#!/usr/bin/python3
"""Converts the official SuperPoint / LightGlue checkpoints to safetensors for the C++ engine.

    /usr/bin/python3 training/convert_official.py superpoint_v1.pth superpoint_v1.safetensors
    /usr/bin/python3 training/convert_official.py superpoint_lightglue.pth superpoint_lightglue.safetensors

Tensor names and shapes are kept. The one change is the rename the official LightGlue loader
itself applies to the released file (`self_attn.{i}.*` -> `transformers.{i}.self_attn.*`, and the
same for `cross_attn`), so that the file matches the module layout. The model kind is recognised
from the keys; the file is then loaded strictly into the reference model of supervins_models
(which raises on any missing, extra or mis-shaped tensor), so a converted file is known to be
complete. Non-float entries (counters) are dropped.
"""

import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from supervins_models import LightGlue, SuperPoint, rename_official_keys  # noqa: E402
from supervins_models.safetensors_io import save_file  # noqa: E402


def _strip_prefix(state, prefix):
    if state and all(k.startswith(prefix) for k in state):
        return {k[len(prefix):]: v for k, v in state.items()}
    return state


def load_state_dict(path: str) -> dict:
    state = torch.load(path, map_location="cpu")
    if isinstance(state, dict) and "model_state_dict" in state:
        state = state["model_state_dict"]
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise ValueError(f"{path}: not a state dict")
    state = _strip_prefix(state, "module.")
    return {k: v for k, v in state.items() if torch.is_tensor(v) and v.is_floating_point()}


def superpoint_model_for(state: dict) -> SuperPoint:
    try:
        widths = [state[f"{n}.weight"].shape[0] for n in ("conv1a", "conv2a", "conv3a", "conv4a", "convPa")]
        descriptor_dim = state["convDb.weight"].shape[0]
    except KeyError as e:
        raise ValueError(f"SuperPoint checkpoint lacks tensor {e}") from None
    return SuperPoint(widths=widths, descriptor_dim=descriptor_dim)


def lightglue_model_for(state: dict) -> LightGlue:
    layers = 1 + max(int(k.split(".")[1]) for k in state if k.startswith("transformers."))
    state_names = set(state)
    try:
        descriptor_dim = state["transformers.0.self_attn.out_proj.weight"].shape[0]
        head_dim = 2 * state["posenc.Wr.weight"].shape[0]
    except KeyError as e:
        raise ValueError(f"LightGlue checkpoint lacks tensor {e}") from None
    input_dim = state["input_proj.weight"].shape[1] if "input_proj.weight" in state_names else descriptor_dim
    return LightGlue(input_dim=input_dim, descriptor_dim=descriptor_dim, n_layers=layers,
                     num_heads=descriptor_dim // head_dim)


def convert(path_in: str, path_out: str) -> str:
    state = load_state_dict(path_in)
    if "conv1a.weight" in state:
        kind = "superpoint"
        model = superpoint_model_for(state)
    elif "posenc.Wr.weight" in state:
        kind = "lightglue"
        n = 1 + max([int(k.split(".")[1]) for k in state if k.split(".")[0] in ("self_attn", "cross_attn",
                                                                                 "transformers")])
        state = rename_official_keys(state, n)
        model = lightglue_model_for(state)
    else:
        raise ValueError(f"{path_in}: neither a SuperPoint nor a LightGlue state dict")
    # Buffers the official code registers but that are not weights.
    state.pop("confidence_thresholds", None)
    model.load_state_dict(state, strict=True)  # names and shapes must match the architecture
    metadata = {"model": kind, "source": os.path.basename(path_in)}
    if kind == "lightglue":
        metadata.update(input_dim=model.input_dim, descriptor_dim=model.descriptor_dim, n_layers=model.n_layers,
                        num_heads=model.num_heads)
    save_file({k: v.float() for k, v in state.items()}, path_out, metadata)
    return kind


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", help="superpoint_v1.pth or superpoint_lightglue.pth (or compatible)")
    parser.add_argument("output", help="output .safetensors")
    args = parser.parse_args()
    try:
        kind = convert(args.checkpoint, args.output)
    except (ValueError, RuntimeError, KeyError, OSError) as e:
        print(f"convert_official: error: {e}", file=sys.stderr)
        return 1
    print(f"convert_official: {kind} -> {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
