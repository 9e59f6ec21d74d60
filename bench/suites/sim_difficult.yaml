# Difficult motion (issue 21): the hard suite's MH_04 motion (bench/suites/sim_hard.yaml, same
# seed and offset, so the same scene and path as MH04_normal) under the `dark` preset.
# `supervins sim --suite bench/suites/sim_difficult.yaml --out build/sim-i21` writes it;
# bench/drift_analysis.py measures yaw, position, scale and bias drift on a run of it.
description: SuperVINS difficult-motion sequences (issue 21)
sequences:
  - {name: MH04_dark, preset: dark, seed: 304, duration_s: 60, motion: {trajectory: "euroc:MH_04_difficult.csv", start_offset_s: 10}}
