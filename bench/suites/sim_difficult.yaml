# Difficult motion (issue 21): the hard suite's MH_04 motion (bench/suites/sim_hard.yaml, same
# seed and offset, so the same scene and path as its MH04_normal, repeated here) under the `dark`
# preset and under `normal`. `make bench-difficult` writes them into build/sim-difficult and runs
# bench/run_difficult.py (KLT, mono and stereo, bench/drift_analysis.py's yaw, scale and bias
# drift); `supervins sim --suite bench/suites/sim_difficult.yaml --out DIR` writes them alone.
description: SuperVINS difficult-motion sequences (issue 21)
sequences:
  - {name: MH04_dark, preset: dark, seed: 304, duration_s: 60, motion: {trajectory: "euroc:MH_04_difficult.csv", start_offset_s: 10}}
  - {name: MH04_normal, preset: normal, seed: 304, duration_s: 60, motion: {trajectory: "euroc:MH_04_difficult.csv", start_offset_s: 10}}
