#!/usr/bin/env bash
# The README's demo: runs the main job on a built-in default and writes a report.
# Today: a ground-truth path and a drifting estimate of it, evaluated with `supervins eval`
# (the simulator and the estimator replace the synthetic estimate as they land).
set -euo pipefail
build=${1:-build}
bin="$build/bin/supervins"
out="$build/demo"
mkdir -p "$out"
"$bin" demo-trajectories --out "$out" --duration 60
"$bin" eval --gt "$out/groundtruth.tum" --est "$out/estimate.tum" --align posyaw \
  --json "$out/evaluation.json" --report "$out/report.html"
echo "demo: open $out/report.html"
