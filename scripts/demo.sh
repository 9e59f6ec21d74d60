#!/usr/bin/env bash
# The README's demo, end to end: simulate a short sequence (stereo camera + IMU with exact ground
# truth), run the visual-inertial estimator with loop closure on it with its HTML report (what
# ran, timings, tracking over time, status, the trajectory against the ground truth with the loop
# closures, frames with their tracks), and score the trajectory (evaluation JSON and page). A few
# minutes on 2 cores.
#   scripts/demo.sh [BUILD]
# Environment: FRONTEND (superpoint | hybrid | klt, default superpoint: the learned front end with
# the project's shipped weights in models/; hybrid: the same networks with KLT carrying the tracks,
# config/sim_*_imu_hybrid.yaml),
# MODE (stereo | mono, default stereo), DURATION (simulated
# seconds, default 20).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
bin="$build/bin/supervins"
out="$build/demo"
FRONTEND=${FRONTEND:-superpoint}
MODE=${MODE:-stereo}
DURATION=${DURATION:-20}
case "$FRONTEND" in
  klt) config="$repo/config/sim_${MODE}_imu.yaml" ;;
  superpoint) config="$repo/config/sim_${MODE}_imu_superpoint.yaml" ;;
  hybrid) config="$repo/config/sim_${MODE}_imu_hybrid.yaml" ;;
  *) echo "demo: FRONTEND must be superpoint, hybrid or klt, not '$FRONTEND' (xfeat needs third-party weights: bench/run_suite.py)" >&2; exit 2 ;;
esac
case "$MODE" in
  stereo | mono) ;;
  *) echo "demo: MODE must be stereo or mono, not '$MODE'" >&2; exit 2 ;;
esac
mkdir -p "$out"
"$bin" sim --preset normal --duration "$DURATION" --out "$out/sequence" --overwrite
"$bin" run --dataset "$out/sequence" --config "$config" --"$MODE" \
  --frontend "$FRONTEND" --out "$out/trajectory.tum" --stats "$out/run.json" --report "$out/report.html" \
  --out-loop "$out/trajectory_loop.tum"
"$bin" eval --gt "$out/sequence/mav0/state_groundtruth_estimate0/data.csv" --est "$out/trajectory.tum" \
  --align posyaw --json "$out/evaluation.json" --report "$out/evaluation.html"
echo "demo: open $out/report.html (the run; the evaluation alone: $out/evaluation.html)"
