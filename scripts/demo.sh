#!/usr/bin/env bash
# The README's demo, end to end: simulate a short sequence (stereo camera + IMU with exact ground
# truth), run the visual-inertial estimator on it, score its trajectory against the ground truth
# and write the HTML report. A few minutes on 2 cores.
#   scripts/demo.sh [BUILD]
# Environment: FRONTEND (klt | superpoint | xfeat, default klt), MODE (stereo | mono, default
# stereo), DURATION (simulated seconds, default 20).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
bin="$build/bin/supervins"
out="$build/demo"
FRONTEND=${FRONTEND:-klt}
MODE=${MODE:-stereo}
DURATION=${DURATION:-20}
mkdir -p "$out"
"$bin" sim --preset normal --duration "$DURATION" --out "$out/sequence" --overwrite
"$bin" run --dataset "$out/sequence" --config "$repo/config/sim_${MODE}_imu.yaml" --"$MODE" \
  --frontend "$FRONTEND" --out "$out/trajectory.tum" --stats "$out/run.json"
"$bin" eval --gt "$out/sequence/mav0/state_groundtruth_estimate0/data.csv" --est "$out/trajectory.tum" \
  --align posyaw --json "$out/evaluation.json" --report "$out/report.html"
echo "demo: open $out/report.html"
