%YAML:1.0
# The project's own learned front-end weights (trained by `make train-models`, described in
# models/MODEL_CARD.md). Paths are relative to this file's folder, as the front-end config reads
# `extractor_weight_path` / `matcher_weight_path` (SuperVINS' keys).
extractor_weight_path: "../models/superpoint_supervins.safetensors"
matcher_weight_path: "../models/lightglue_supervins.safetensors"

# Inference settings the weights were trained and evaluated with (models/MODEL_CARD.md).
# SuperPoint: detector probability threshold and NMS radius [px]; widths and descriptor size
# are read from the weights file.
superpoint_keypoint_threshold: 0.005
superpoint_nms_radius: 4
# LightGlue: match-probability filter; adaptive depth / width as in the official defaults.
lightglue_filter_threshold: 0.1
lightglue_depth_confidence: 0.95
lightglue_width_confidence: 0.99
