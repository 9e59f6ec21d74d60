#!/usr/bin/env bash
# Reproduces the shipped weights from nothing: models/superpoint_supervins.safetensors,
# models/lightglue_supervins.safetensors, and the metrics in models/MODEL_CARD.md.
#
#   make train-models                      # CPU, round 3 (the shipped weights): round 1's chain (its
#                                          # matcher is round 3's starting point), round 2's detector
#                                          # stages, then round 3's joint training and matcher
#                                          # (about 3.5 hours on the shared 2-core machine)
#   DEVICE=cuda make train-models          # the same recipe on a GPU
#   ROUND=1 make train-models              # round 1 alone (about 1.5 hours), see below
#   ROUND=2 make train-models              # round 2 (about 2 hours), see below
#   ROUND=4 make train-models              # round 3 + the matcher continued on simulator frame pairs
#                                          # (needs the built `supervins` binary: $SUPERVINS, default
#                                          # build/bin/supervins; about 10 min of simulation + 25 min)
#   ROUND=5 make train-models              # round 3 + distillation from XFeat (the teacher read from
#                                          # ../shared/weights at training time, never copied), hard
#                                          # augmentations, round 3's matcher (about 1.2 hours after
#                                          # round 3's chain on the shared 2-core machine); writes
#                                          # training/runs/round5/, not models/ (not shipped)
#
# Every stage is resumable: run it again after an interruption and it goes on from its last
# checkpoint (training/runs/<stage>/checkpoint.pt). FRESH=1 starts every stage over.
# Generated data (synthetic shapes, pseudo labels) lives in training/data/, checkpoints and logs
# in training/runs/; both are git-ignored.
#
# ROUND=3 (default) is the recipe of the shipped weights (the encoder learns with training-only
# batch normalisation, folded at export; LightGlue from round 1's matcher on more degraded pairs);
# ROUND=1 the first round (shipped until round 3); ROUND=2 the second round, evaluated and not
# shipped (worse than round 1 in the degraded conditions: models/MODEL_CARD.md, "Rounds").
# Since round 1 was trained the photograph set is the textured one (training/supervins_training/
# photos.py), so ROUND=1 now trains on other crops than round 1's files saw: same recipe, not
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
ROUND=${ROUND:-3}

# Stages shared by the rounds (functions, so that each round is the same commands as before).
round1_chain() {  # round 1 stages 1-4 (round 3 starts its matcher from round 1's)
  echo "== 1/5 MagicPoint on synthetic shapes"
  $PY training/train_magicpoint.py "${COMMON[@]}" --steps 1500 --num-images 12000
  echo "== 2/5 homographic adaptation on the training photographs"
  $PY training/homographic_adaptation.py "${COMMON[@]}" --output training/data/ha_labels.npz
  echo "== 3/5 joint detector + descriptor training"
  $PY training/train_superpoint.py "${COMMON[@]}" --labels training/data/ha_labels.npz --steps 600
  echo "== 4/5 LightGlue on our descriptors"
  $PY training/train_lightglue.py "${COMMON[@]}" --labels training/data/ha_labels.npz --steps 400
}
round2_detector() {  # round 2 stages 1-2: MagicPoint continuation, small-crop homographic adaptation
  echo "== 1/5 MagicPoint on synthetic shapes (1500 steps, then a 2000-step continuation on other batches)"
  $PY training/train_magicpoint.py "${COMMON[@]}" --steps 1500 --num-images 12000
  $PY training/train_magicpoint.py "${COMMON[@]}" --steps 2000 --num-images 12000 --init $RUNS/magicpoint/model.pt \
    --run-dir $RUNS/magicpoint2 --lr 5e-4 --warmup 0.02 --stream 1
  echo "== 2/5 homographic adaptation on the textured training photographs"
  $PY training/homographic_adaptation.py "${COMMON[@]}" --detector $RUNS/magicpoint2/model.pt \
    --run-dir $RUNS/homographic_adaptation2 --crops-per-photo 50 --crop-min 0.15 --crop-max 0.5 \
    --homographies 24 --threshold 0.005 --max-keypoints 300 --output training/data/ha2_labels.npz
}

if [ "${ROUND}" = 1 ]; then
  round1_chain
  echo "== 5/5 export, checks of the evaluation, evaluation (models/MODEL_CARD.md), golden output"
  $PY training/export_models.py
elif [ "${ROUND}" = 2 ]; then
  LABELS=training/data/ha2_labels.npz
  round2_detector
  echo "== 3/5 joint training with the whole encoder frozen (detector and descriptor heads)"
  $PY training/train_superpoint.py "${COMMON[@]}" --labels "$LABELS" --init $RUNS/magicpoint2/model.pt \
    --run-dir $RUNS/superpoint2c --steps 800 --batch 4 --synthetic 8 --freeze conv1,conv2,conv3,conv4 \
    --descriptor-weight 1.0 --lr 5e-4 --threads 1
  echo "== 4/5 LightGlue on our descriptors"
  $PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --superpoint $RUNS/superpoint2c/model.pt \
    --run-dir $RUNS/lightglue2 --steps 400 --lr 5e-4
  echo "== 5/5 export, checks of the evaluation, evaluation (models/MODEL_CARD.md), golden output"
  $PY training/export_models.py --superpoint $RUNS/superpoint2c/model.pt --lightglue $RUNS/lightglue2/model.pt
elif [ "${ROUND}" = 5 ]; then
  # Round 5 (models/MODEL_CARD.md, "Rounds"): from round 3's SuperPoint (R3_SUPERPOINT, default round
  # 3's run; the figures were measured from models/superpoint_supervins.safetensors at commit ec70e7e,
  # which is that file) and round 3's matcher (R3_LIGHTGLUE).
  R3_SUPERPOINT=${R3_SUPERPOINT:-$RUNS/superpoint3a/model.pt}
  R3_LIGHTGLUE=${R3_LIGHTGLUE:-$RUNS/lightglue3b/model.pt}
  if [ ! -f "$R3_SUPERPOINT" ] || [ ! -f "$R3_LIGHTGLUE" ]; then
    ROUND=3 "$0"  # round 3 first (resumable; as ROUND=3 does, it writes models/ and the golden output)
  fi
  TEACHER=${TEACHER:-../shared/weights/xfeat_lightglue_onnx/xfeat_1024_640x360.onnx}
  if [ ! -f "$TEACHER" ]; then
    echo "ROUND=5 needs the teacher $TEACHER (../shared/weights, Apache-2.0; see models/MODEL_CARD.md)" >&2
    exit 2
  fi
  $PY training/test_distill.py --teacher "$TEACHER"
  echo "== 5a pseudo labels of round 3's detector on the training photographs (the self-supervised detector term)"
  $PY training/homographic_adaptation.py "${COMMON[@]}" --detector "$R3_SUPERPOINT" \
    --run-dir $RUNS/homographic_adaptation5 --crops-per-photo 30 --crop-min 0.15 --crop-max 0.5 \
    --homographies 10 --threshold 0.005 --max-keypoints 300 --output training/data/ha5_labels.npz --threads 1
  echo "== 5b SuperPoint distilled from XFeat (detector KL x3, relational descriptors x2) + round 3's losses, hard augmentations"
  # A 500-step one-cycle schedule ended after step 400 (the session's time; the LR was down to ~10 %
  # of its peak): the figures in models/MODEL_CARD.md are of that state.
  $PY training/train_superpoint.py "${COMMON[@]}" --labels training/data/ha5_labels.npz --init "$R3_SUPERPOINT" \
    --init-descriptor --run-dir $RUNS/superpoint5 --steps 500 --stop-after 400 --batch 4 --synthetic 8 --batchnorm \
    --encoder-lr 1e-4 --lr 3e-4 --clip-grad 5 --hard-augment --teacher "$TEACHER" \
    --distill-detector-weight 3 --distill-descriptor-weight 2 --log-activations --threads 2
  # The matcher stays round 3's (R3_LIGHTGLUE): a LightGlue continuation on round 5's descriptors
  # (train_lightglue.py --init "$R3_LIGHTGLUE" --superpoint $RUNS/superpoint5/model.pt) did not fit
  # in the session that trained round 5 (models/MODEL_CARD.md, "Rounds", round 5).
  echo "== 5c export to training/runs/round5 and the rulers (models/ is not touched: round 5 is not shipped)"
  $PY training/export_models.py --superpoint $RUNS/superpoint5/model_bn.pt --lightglue "$R3_LIGHTGLUE" \
    --out-dir $RUNS/round5
  $PY training/eval_features.py --superpoint $RUNS/round5/superpoint_supervins.safetensors \
    --lightglue $RUNS/round5/lightglue_supervins.safetensors --results $RUNS/round5/eval_results.json --card ''
  $PY training/eval_corner_localisation.py --superpoint $RUNS/round5/superpoint_supervins.safetensors \
    --json $RUNS/round5/corners.json
  exit 0
elif [ "${ROUND}" = 3 ] || [ "${ROUND}" = 4 ]; then
  LABELS=training/data/ha2_labels.npz
  round1_chain     # its matcher initialises round 3's
  round2_detector  # MagicPoint continuation and its pseudo labels
  $PY training/test_batchnorm_fold.py
  echo "== 3/5 joint training, the encoder learning with batch normalisation (folded into the convs at the end)"
  $PY training/train_superpoint.py "${COMMON[@]}" --labels "$LABELS" --init $RUNS/magicpoint2/model.pt \
    --run-dir $RUNS/superpoint3a --steps 700 --batch 4 --synthetic 8 --descriptor-weight 1.0 --lr 5e-4 \
    --batchnorm --encoder-lr 1e-4 --clip-grad 5 --log-activations --threads 1
  echo "== 4/5 LightGlue on our descriptors, from round 1's matcher, more degraded pairs"
  $PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --superpoint $RUNS/superpoint3a/model.pt \
    --run-dir $RUNS/lightglue3 --init $RUNS/lightglue/model.pt --steps 500 --lr 5e-4 --degrade-p 0.85
  # A second 500-step schedule from there, at a lower LR and on other pairs (seed 1): the first one's
  # loss was still falling, and this continuation is better on every degraded condition.
  $PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --superpoint $RUNS/superpoint3a/model.pt \
    --run-dir $RUNS/lightglue3b --init $RUNS/lightglue3/model.pt --steps 500 --lr 2e-4 --degrade-p 0.85 --seed 1
  LIGHTGLUE=$RUNS/lightglue3b/model.pt
  if [ "${ROUND}" = 4 ]; then
    # Round 4: simulator frame pairs with ground-truth correspondences from depth and poses (the
    # motion statistics of VIO), half of every batch, the other half homography pairs as before.
    SUPERVINS=${SUPERVINS:-build/bin/supervins}
    if [ ! -x "$SUPERVINS" ]; then
      echo "ROUND=4 needs the supervins binary at $SUPERVINS (make build, or SUPERVINS=path/to/supervins)" >&2
      exit 2
    fi
    $PY training/test_sim_pairs.py --supervins "$SUPERVINS"  # the ground truth's geometry, photometrically
    echo "== 4b/5 simulator sequences with depth: training suite and held-out evaluation suite"
    for suite in train eval; do
      if [ ! -f training/data/sim_$suite/.complete ] || [ "${FRESH:-0}" = 1 ]; then
        "$SUPERVINS" sim --suite training/sim_${suite/train/training}_suite.yaml --depth --overwrite \
          --out training/data/sim_$suite
        touch training/data/sim_$suite/.complete
      fi
    done
    echo "== 4c/5 LightGlue continued on simulator + homography pairs"
    $PY training/train_lightglue.py "${COMMON[@]}" --labels "$LABELS" --superpoint $RUNS/superpoint3a/model.pt \
      --run-dir $RUNS/lightglue4 --init $RUNS/lightglue3b/model.pt --steps 500 --lr 2e-4 --degrade-p 0.85 --seed 2 \
      --sim-sequences training/data/sim_train --sim-fraction 0.5
    LIGHTGLUE=$RUNS/lightglue4/model.pt
  fi
  echo "== 5/5 export, checks of the evaluation, evaluation (models/MODEL_CARD.md), golden output"
  $PY training/export_models.py --superpoint $RUNS/superpoint3a/model_bn.pt --lightglue "$LIGHTGLUE"
  $PY training/eval_adaptive_depth.py
  if [ "${ROUND}" = 4 ]; then
    $PY training/eval_sim_pairs.py --lightglue "round4=models/lightglue_supervins.safetensors" \
      --json models/eval_sim_pairs.json
  fi
else
  echo "ROUND must be 1, 2, 3, 4 or 5" >&2
  exit 2
fi
$PY training/check_evaluation.py
$PY training/eval_features.py
$PY training/make_golden.py  # the CI golden test's expected output for these weights
