# The simulated benchmark suite: `make sim-suite` (or `supervins sim --suite bench/suites/sim.yaml
# --out build/sim-suite`) writes each sequence into build/sim-suite/<name>/ as an EuRoC/ASL
# folder. Later issues benchmark the front end and the estimator on it.
#
# Motion comes from the real EuRoC ground truth (../shared/data/real/openvins_euroc_groundtruth):
# V* sequences fly Vicon-room paths inside a Vicon-room-sized scene, MH* sequences fly
# machine-hall paths in a machine-hall-sized scene (scene.kind: auto picks it from the path).
# Every sequence is 60 s. Sequences that share a trajectory and a seed share the scene and the
# path exactly, so e.g. V101_normal and V101_dark differ only in the imaging. `fast` plays the
# same path at 2x, so it uses 120 s of the source trajectory.
# Every key of docs/simulator.md can be set per sequence.
description: SuperVINS simulated suite v1 (normal, dark, blur, dark_blur, fast on V and MH motion)
sequences:
  - {name: V101_normal,    preset: normal,    seed: 101, duration_s: 60, motion: {trajectory: "euroc:V1_01_easy_original.txt"}}
  - {name: V101_dark,      preset: dark,      seed: 101, duration_s: 60, motion: {trajectory: "euroc:V1_01_easy_original.txt"}}
  - {name: V101_blur,      preset: blur,      seed: 101, duration_s: 60, motion: {trajectory: "euroc:V1_01_easy_original.txt"}}
  - {name: V101_dark_blur, preset: dark_blur, seed: 101, duration_s: 60, motion: {trajectory: "euroc:V1_01_easy_original.txt"}}
  - {name: V101_fast,      preset: fast,      seed: 101, duration_s: 60, motion: {trajectory: "euroc:V1_01_easy_original.txt"}}
  - {name: V202_dark_blur, preset: dark_blur, seed: 202, duration_s: 60, motion: {trajectory: "euroc:V2_02_medium.csv"}}
  - {name: MH01_normal,    preset: normal,    seed: 301, duration_s: 60, motion: {trajectory: "euroc:MH_01_easy.txt"}}
  - {name: MH01_dark,      preset: dark,      seed: 301, duration_s: 60, motion: {trajectory: "euroc:MH_01_easy.txt"}}
  - {name: MH01_blur,      preset: blur,      seed: 301, duration_s: 60, motion: {trajectory: "euroc:MH_01_easy.txt"}}
  - {name: MH01_dark_blur, preset: dark_blur, seed: 301, duration_s: 60, motion: {trajectory: "euroc:MH_01_easy.txt"}}
  - {name: MH01_fast,      preset: fast,      seed: 301, duration_s: 60, motion: {trajectory: "euroc:MH_01_easy.txt"}}
  - {name: MH03_blur,      preset: blur,      seed: 303, duration_s: 60, motion: {trajectory: "euroc:MH_03_medium.txt", start_offset_s: 10}}
