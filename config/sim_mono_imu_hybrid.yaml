%YAML:1.0
# Simulated sequences (`supervins sim`, bench/suites/sim.yaml), mono + IMU, the KLT-first hybrid front end: sim_mono_imu_superpoint.yaml
# (the project's SuperPoint + LightGlue) with KLT carrying the tracks between frames
# (learned_temporal_matcher: klt) and the networks at 564 px (learned_long_side), the setting
# measured in docs/benchmarks.md ("The KLT-first hybrid").
#   supervins run --frontend hybrid --dataset <sequence> --config config/sim_mono_imu_hybrid.yaml --out traj.tum

imu: 1
num_of_cam: 1

estimate_extrinsic: 0   # the simulator's extrinsics are exact
multiple_thread: 1

#feature tracker parameters (SuperVINS' keys)
max_cnt: 150
min_dist: 20                  # the mask radius r [px]
freq: 0
F_threshold: 1.0              # used by --frontend klt only
show_track: 0
flow_back: 1                  # used by --frontend klt only
klt_anchor_refine: 1          # KLT-carried and KLT-refined tracks aligned with their first patch (docs/benchmarks.md, issue 21)
matche_score_threshold: 0.2   # LightGlue match probability
ransacReprojThreshold: 3.0    # matching-enhancement RANSAC threshold [px of a 460 px focal length]
extractor_weight_path: "../models/superpoint_supervins.safetensors"
matcher_weight_path: "../models/lightglue_supervins.safetensors"

#learned front end (ours, src/supervins/frontend/learned_tracker_config.h)
learned_long_side: 564        # the networks see 564x360 (0.75 of 752x480): KLT tracks from SuperPoint's full-detail corners; 376 px keypoints are poor KLT windows (docs/benchmarks.md)
learned_max_keypoints: 300    # LightGlue is most of the frame: 300 keypoints cost 0.72x of 400 (docs/notes/benchmarks-log.md), still 2x max_cnt
superpoint_keypoint_threshold: 0.005
superpoint_nms_radius: 4
learned_ransac_model: homography
recovery_frames: 2
learned_stereo: 1
learned_klt_refine: 1          # KLT refines each matched position from the previous frame
learned_klt_max_px: 3.0
nn_precision: bf16             # SuperPoint convolutions in bfloat16: 1.7x faster extraction, ATE no worse (docs/notes/benchmarks-log.md); fp32 on CPUs without AVX512-BF16
learned_temporal_matcher: klt  # the KLT-first hybrid: KLT carries the tracks, the networks start new ones and recover lost ones
learned_klt_continue: 1        # KLT follows tracks LightGlue missed (mono needs long tracks to initialise)

#optimization parameters
max_solver_time: 0.04
max_num_iterations: 8
keyframe_parallax: 10.0

g_norm: 9.81            # the simulator's gravity

estimate_td: 0          # simulated camera and IMU share one clock
td: 0.0
