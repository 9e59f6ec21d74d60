#!/usr/bin/env bash
# Reproduces the shipped weights from nothing: models/superpoint_supervins.safetensors,
# models/lightglue_supervins.safetensors, and the metrics in models/MODEL_CARD.md.
#
#   make train-models                      # CPU (about 2 hours on an idle 2-core machine)
#   DEVICE=cuda make train-models          # the same recipe on a GPU
#
# Every stage is resumable: run it again after an interruption and it goes on from its last
# checkpoint (training/runs/<stage>/checkpoint.pt). FRESH=1 starts every stage over.
# Generated data (synthetic shapes, pseudo labels) lives in training/data/, checkpoints and logs
# in training/runs/; both are git-ignored.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=/usr/bin/python3
TCMALLOC=/usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4
if [ -e "$TCMALLOC" ]; then export LD_PRELOAD="$TCMALLOC"; fi  # ~4x faster CPU training steps
DEVICE=${DEVICE:-cpu}
COMMON=(--device "$DEVICE")
if [ "${FRESH:-0}" = 1 ]; then COMMON+=(--fresh); fi
LABELS=training/data/ha_labels.npz

echo "== 1/5 MagicPoint on synthetic shapes"
$PY training/train_magicpoint.py "${COMMON[@]}" --steps 1500 --num-images 12000
echo "== 2/5 homographic adaptation on the training photographs"
$PY training/homographic_adaptation.py "${COMMON[@]}" --output "$LABELS"
echo "== 3/5 joint detector + descriptor training"
$PY training/train_superpoint.py "${COMMON[@]}" --labels "$LABELS" --steps 600
echo "== 4/5 LightGlue on our descriptors"
$PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --steps 400
echo "== 5/5 export, evaluation (models/MODEL_CARD.md), golden output of the C++ test"
$PY training/export_models.py
$PY training/eval_features.py
$PY training/make_golden.py  # the CI golden test's expected output for these weights
