#!/usr/bin/env bash
# Reproduces the shipped weights from nothing: models/superpoint_supervins.safetensors,
# models/lightglue_supervins.safetensors, and the metrics in models/MODEL_CARD.md.
#
#   make train-models                      # CPU (round 1: about 1.5 hours on the shared 2-core machine)
#   DEVICE=cuda make train-models          # the same recipe on a GPU
#   ROUND=2 make train-models              # round 2 (about 2 hours), see below
#
# Every stage is resumable: run it again after an interruption and it goes on from its last
# checkpoint (training/runs/<stage>/checkpoint.pt). FRESH=1 starts every stage over.
# Generated data (synthetic shapes, pseudo labels) lives in training/data/, checkpoints and logs
# in training/runs/; both are git-ignored.
#
# ROUND=1 (default) is the recipe of the shipped weights; ROUND=2 the second round, evaluated and
# not shipped (worse than round 1 in the degraded conditions: models/MODEL_CARD.md, "Rounds").
# Since round 1 was trained the photograph set is the textured one (training/supervins_training/
# photos.py), so ROUND=1 now trains on other crops than the shipped files saw: same recipe, not
# bit-identical weights.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=/usr/bin/python3
TCMALLOC=/usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4
if [ -e "$TCMALLOC" ]; then export LD_PRELOAD="$TCMALLOC"; fi  # ~4x faster CPU training steps
DEVICE=${DEVICE:-cpu}
COMMON=(--device "$DEVICE")
if [ "${FRESH:-0}" = 1 ]; then COMMON+=(--fresh); fi
RUNS=training/runs

if [ "${ROUND:-1}" = 1 ]; then
  LABELS=training/data/ha_labels.npz
  echo "== 1/5 MagicPoint on synthetic shapes"
  $PY training/train_magicpoint.py "${COMMON[@]}" --steps 1500 --num-images 12000
  echo "== 2/5 homographic adaptation on the training photographs"
  $PY training/homographic_adaptation.py "${COMMON[@]}" --output "$LABELS"
  echo "== 3/5 joint detector + descriptor training"
  $PY training/train_superpoint.py "${COMMON[@]}" --labels "$LABELS" --steps 600
  echo "== 4/5 LightGlue on our descriptors"
  $PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --steps 400
  echo "== 5/5 export, checks of the evaluation, evaluation (models/MODEL_CARD.md), golden output"
  $PY training/export_models.py
elif [ "${ROUND}" = 2 ]; then
  LABELS=training/data/ha2_labels.npz
  echo "== 1/5 MagicPoint on synthetic shapes (1500 steps, then a 2000-step continuation on other batches)"
  $PY training/train_magicpoint.py "${COMMON[@]}" --steps 1500 --num-images 12000
  $PY training/train_magicpoint.py "${COMMON[@]}" --steps 2000 --num-images 12000 --init $RUNS/magicpoint/model.pt \
    --run-dir $RUNS/magicpoint2 --lr 5e-4 --warmup 0.02 --stream 1
  echo "== 2/5 homographic adaptation on the textured training photographs"
  $PY training/homographic_adaptation.py "${COMMON[@]}" --detector $RUNS/magicpoint2/model.pt \
    --run-dir $RUNS/homographic_adaptation2 --crops-per-photo 50 --crop-min 0.15 --crop-max 0.5 \
    --homographies 24 --threshold 0.005 --max-keypoints 300 --output "$LABELS"
  echo "== 3/5 joint training with the whole encoder frozen (detector and descriptor heads)"
  $PY training/train_superpoint.py "${COMMON[@]}" --labels "$LABELS" --init $RUNS/magicpoint2/model.pt \
    --run-dir $RUNS/superpoint2c --steps 800 --batch 4 --synthetic 8 --freeze conv1,conv2,conv3,conv4 \
    --descriptor-weight 1.0 --lr 5e-4 --threads 1
  echo "== 4/5 LightGlue on our descriptors"
  $PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --superpoint $RUNS/superpoint2c/model.pt \
    --run-dir $RUNS/lightglue2 --steps 400 --lr 5e-4
  echo "== 5/5 export, checks of the evaluation, evaluation (models/MODEL_CARD.md), golden output"
  $PY training/export_models.py --superpoint $RUNS/superpoint2c/model.pt --lightglue $RUNS/lightglue2/model.pt
else
  echo "ROUND must be 1 or 2" >&2
  exit 2
fi
$PY training/check_evaluation.py
$PY training/eval_features.py
$PY training/make_golden.py  # the CI golden test's expected output for these weights
