#!/usr/bin/python3
"""Extracts the weights of a PyTorch-exported ONNX model into a safetensors file with the
PyTorch state-dict names that the C++ engine and supervins_models use.

Named initializers keep their names (an optional `net.` wrapper prefix is dropped). Initializers
that the exporter renamed (`onnx::MatMul_982`, `onnx::Conv_604`, ...) get the name of the module
that first consumes them, recovered from the node's scope (`/net/transformers.0/self_attn/Wqkv/
MatMul` -> `transformers.0.self_attn.Wqkv.weight`). MatMul weights are [in, out] in ONNX and are
transposed back to torch's Linear layout [out, in]. Conv weights after BatchNorm folding come with
a bias (input 2 of the Conv). Scalars and shape constants are not weights and are dropped.

    /usr/bin/python3 training/onnx_to_safetensors.py IN.onnx OUT.safetensors [--model lightglue|xfeat]

Works on the noahzhy/xfeat_lightglue_onnx exports in ../shared/weights (lighterglue_L3.onnx,
xfeat_*_640x360.onnx), whose nodes carry their module scopes.
"""

import argparse
import os
import re
import sys

import numpy as np
import onnx
from onnx import numpy_helper

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from supervins_models.safetensors_io import save_file  # noqa: E402


def module_path_of(node_name: str) -> str:
    """'/net/block1/block1.0/layer/layer.0/Conv' -> 'block1.0.layer.0'."""
    parts = [p for p in node_name.split("/") if p]
    if not parts:
        raise ValueError(f"node without a scope name: '{node_name}'")
    parts = parts[:-1]  # the op itself
    if parts and parts[0] == "net":
        parts = parts[1:]
    kept = []
    for i, part in enumerate(parts):
        nxt = parts[i + 1] if i + 1 < len(parts) else None
        if nxt is not None and nxt.startswith(part + "."):
            continue  # a Sequential/ModuleList scope followed by its child's full name
        kept.append(re.sub(r"_\d+$", "", part))
    return ".".join(kept)


def extract(model: onnx.ModelProto) -> dict:
    graph = model.graph
    consumers = {}
    for node in graph.node:
        for index, name in enumerate(node.input):
            consumers.setdefault(name, []).append((node, index))
    out = {}
    for init in graph.initializer:
        array = numpy_helper.to_array(init)
        if array.dtype != np.float32 or array.ndim == 0:
            continue
        name = init.name
        if re.match(r"^(net\.)?[A-Za-z_][\w]*(\.\w+)*\.(weight|bias)$", name):
            key = name[4:] if name.startswith("net.") else name
            out[key] = array
            continue
        uses = consumers.get(name, [])
        if not uses:
            continue
        node, index = uses[0]
        if node.op_type == "MatMul" and index == 1 and array.ndim == 2:
            out[module_path_of(node.name) + ".weight"] = np.ascontiguousarray(array.T)
        elif node.op_type in ("Conv", "Gemm") and index in (1, 2):
            out[module_path_of(node.name) + (".weight" if index == 1 else ".bias")] = array
        # anything else (constant scale factors, shapes) is part of the graph, not a weight
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("onnx_file")
    parser.add_argument("output")
    parser.add_argument("--model", choices=["lightglue", "xfeat"], help="written to the file's metadata")
    args = parser.parse_args()
    tensors = extract(onnx.load(args.onnx_file))
    if not tensors:
        print(f"onnx_to_safetensors: no weights found in {args.onnx_file}", file=sys.stderr)
        return 1
    model = args.model or ("lightglue" if any(k.startswith("transformers.") for k in tensors) else "xfeat")
    metadata = {"model": model, "source": os.path.basename(args.onnx_file)}
    if model == "xfeat":
        metadata["folded_batchnorm"] = "true"
    save_file(tensors, args.output, metadata)
    print(f"onnx_to_safetensors: {len(tensors)} tensors -> {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
