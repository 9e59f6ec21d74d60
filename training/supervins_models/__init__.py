"""PyTorch reference models of SuperVINS-C++ (official architectures, our own code).

The C++ engine (src/supervins/nn) reads the same state-dict names from safetensors files; the
parity tests (tests/nn) compare the two. See README.md in this folder.
"""

from .lightglue import LightGlue, rename_official_keys
from .safetensors_io import load_file, save_file
from .superpoint import SuperPoint
from .xfeat import XFeatModel, detect_and_compute

__all__ = ["SuperPoint", "LightGlue", "XFeatModel", "detect_and_compute", "rename_official_keys", "load_file",
           "save_file"]
