# The hard suite (issue 14): conditions in which real cameras break brightness-constancy
# tracking. `make sim-suite SUITE=hard` (or `supervins sim --suite bench/suites/sim_hard.yaml
# --out build/sim-suite-hard`) writes each sequence into build/sim-suite-hard/<name>/; finished
# sequences are skipped, so it can be resumed. `make bench-suite SUITE=hard` benchmarks it.
#
# Four real EuRoC motions (../shared/data/real/openvins_euroc_groundtruth), each flown once
# under `normal` (the reference the issue's "at least 2x KLT's normal ATE" compares with) and
# under hard presets; sequences on the same motion share the seed, so they share the scene's
# geometry and path and differ in light and materials only. Stereo + IMU, 60 s each. What each
# preset models, and its parameters, is in docs/simulator.md ("Hard presets").
description: SuperVINS simulated hard suite (lamps, auto-exposure, changing light, low texture, night)
sequences:
  - {name: V102_normal,      preset: normal,      seed: 102, duration_s: 60, motion: {trajectory: "euroc:V1_02_medium.csv"}}
  - {name: V102_aec,         preset: aec,         seed: 102, duration_s: 60, motion: {trajectory: "euroc:V1_02_medium.csv"}}
  - {name: V102_lights_off,  preset: lights_off,  seed: 102, duration_s: 60, motion: {trajectory: "euroc:V1_02_medium.csv"}}
  - {name: V102_low_texture, preset: low_texture, seed: 102, duration_s: 60, motion: {trajectory: "euroc:V1_02_medium.csv"}}
  - {name: V201_normal,      preset: normal,      seed: 201, duration_s: 60, motion: {trajectory: "euroc:V2_01_easy.csv"}}
  - {name: V201_shadows,     preset: shadows,     seed: 201, duration_s: 60, motion: {trajectory: "euroc:V2_01_easy.csv"}}
  - {name: V201_flicker,     preset: flicker,     seed: 201, duration_s: 60, motion: {trajectory: "euroc:V2_01_easy.csv"}}
  - {name: MH02_normal,      preset: normal,      seed: 302, duration_s: 60, motion: {trajectory: "euroc:MH_02_easy.txt"}}
  - {name: MH02_night,       preset: night,       seed: 302, duration_s: 60, motion: {trajectory: "euroc:MH_02_easy.txt"}}
  - {name: MH02_aec,         preset: aec,         seed: 302, duration_s: 60, motion: {trajectory: "euroc:MH_02_easy.txt"}}
  - {name: MH04_normal,      preset: normal,      seed: 304, duration_s: 60, motion: {trajectory: "euroc:MH_04_difficult.csv", start_offset_s: 10}}
  - {name: MH04_hard,        preset: hard,        seed: 304, duration_s: 60, motion: {trajectory: "euroc:MH_04_difficult.csv", start_offset_s: 10}}
  - {name: MH04_lights_off,  preset: lights_off,  seed: 304, duration_s: 60, motion: {trajectory: "euroc:MH_04_difficult.csv", start_offset_s: 10}}
