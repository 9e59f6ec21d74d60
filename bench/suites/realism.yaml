# The simulator flying the motions of the two real clips, for the realism check (issue 14, item 2;
# docs/simulator.md, "Realism check"): `make realism-check` generates these into build/realism/
# (a sequence whose saved configuration matches is skipped) and runs bench/realism_check.py on
# each real clip against them. Mono (only cam0 is compared), EuRoC's cam0 calibration (the
# simulator's default rig, identical to the clips' cam0/sensor.yaml).
#
# V101_clip_*: the real V1_01 clip (../shared/data/real/kimera_micro_euroc_V1_01: 95 frames, the
#   first 4.7 s of V1_01). OpenVINS' V1_01_easy.csv starts at that clip's first frame, so
#   start_offset_s 0 gives the same 95 stamps.
# MH05_clip_*: the real MH_05 clip (../shared/data/real/euroc_MH05_clip_10s: 200 frames, 9.95 s),
#   flown on that clip's own ground truth, which starts 2 s before its first frame: start_offset_s
#   2 gives the clip's stamps to within 256 ns. The path alone (14 s) would make a Vicon room:
#   scene.kind machine_hall.
description: SuperVINS realism check (the simulator on the real clips' motions)
sequences:
  - {name: V101_clip_normal, preset: normal, seed: 1, duration_s: 4.7, rig: {stereo: false},
     motion: {trajectory: "euroc:V1_01_easy.csv", start_offset_s: 0}}
  - {name: V101_clip_low_texture, preset: low_texture, seed: 1, duration_s: 4.7, rig: {stereo: false},
     motion: {trajectory: "euroc:V1_01_easy.csv", start_offset_s: 0}}
  - {name: MH05_clip_normal, preset: normal, seed: 1, duration_s: 9.95, rig: {stereo: false}, scene: {kind: machine_hall},
     motion: {trajectory: "../../../shared/data/real/euroc_MH05_clip_10s/mav0/state_groundtruth_estimate0/data.csv", start_offset_s: 2}}
  - {name: MH05_clip_dark, preset: dark, seed: 1, duration_s: 9.95, rig: {stereo: false}, scene: {kind: machine_hall},
     motion: {trajectory: "../../../shared/data/real/euroc_MH05_clip_10s/mav0/state_groundtruth_estimate0/data.csv", start_offset_s: 2}}
  - {name: MH05_clip_aec, preset: aec, seed: 1, duration_s: 9.95, rig: {stereo: false}, scene: {kind: machine_hall},
     motion: {trajectory: "../../../shared/data/real/euroc_MH05_clip_10s/mav0/state_groundtruth_estimate0/data.csv", start_offset_s: 2}}
  - {name: MH05_clip_shadows, preset: shadows, seed: 1, duration_s: 9.95, rig: {stereo: false}, scene: {kind: machine_hall},
     motion: {trajectory: "../../../shared/data/real/euroc_MH05_clip_10s/mav0/state_groundtruth_estimate0/data.csv", start_offset_s: 2}}
  - {name: MH05_clip_low_texture, preset: low_texture, seed: 1, duration_s: 9.95, rig: {stereo: false}, scene: {kind: machine_hall},
     motion: {trajectory: "../../../shared/data/real/euroc_MH05_clip_10s/mav0/state_groundtruth_estimate0/data.csv", start_offset_s: 2}}
