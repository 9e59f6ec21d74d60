# Held-out simulator sequences for the matcher's evaluation (training/eval_sim_pairs.py), generated
# by `make train-models` with `supervins sim --suite training/sim_eval_suite.yaml --depth
# --out training/data/sim_eval`. Trajectories and seeds appear neither in the training suite
# (training/sim_training_suite.yaml) nor in the benchmark suite (bench/suites/sim.yaml). On each
# trajectory the four presets fly the same 10 s with the same seed (same scene, same path), so they
# differ only in the imaging, as in the benchmark suite. Mono, 20 Hz.
description: SuperVINS matcher held-out evaluation sequences
sequences:
  - {name: V203_normal,    preset: normal,    seed: 1203, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:V2_03_difficult.csv", start_offset_s: 30}}
  - {name: V203_dark,      preset: dark,      seed: 1203, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:V2_03_difficult.csv", start_offset_s: 30}}
  - {name: V203_blur,      preset: blur,      seed: 1203, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:V2_03_difficult.csv", start_offset_s: 30}}
  - {name: V203_dark_blur, preset: dark_blur, seed: 1203, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:V2_03_difficult.csv", start_offset_s: 30}}
  - {name: MH05_normal,    preset: normal,    seed: 1305, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:MH_05_difficult.csv", start_offset_s: 30}}
  - {name: MH05_dark,      preset: dark,      seed: 1305, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:MH_05_difficult.csv", start_offset_s: 30}}
  - {name: MH05_blur,      preset: blur,      seed: 1305, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:MH_05_difficult.csv", start_offset_s: 30}}
  - {name: MH05_dark_blur, preset: dark_blur, seed: 1305, duration_s: 10, rig: {stereo: false}, motion: {trajectory: "euroc:MH_05_difficult.csv", start_offset_s: 30}}
