%YAML:1.0
# Simulated sequences (`supervins sim`, bench/suites/sim.yaml), stereo + IMU, the learned front end
# (SuperPoint + LightGlue with the SuperVINS matching enhancement, the project's shipped weights).
# Calibration comes from the sequence's own mav0/*/sensor.yaml, as in sim_stereo_imu.yaml.
#   supervins run --frontend superpoint --dataset <sequence> --config config/sim_stereo_imu_superpoint.yaml --out traj.tum

imu: 1
num_of_cam: 2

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
learned_long_side: 376        # the networks see 376x240 (half of 752x480)
learned_max_keypoints: 300    # LightGlue is most of the frame: 300 keypoints cost 0.72x of 400 (docs/notes/benchmarks-log.md), still 2x max_cnt
superpoint_keypoint_threshold: 0.005
superpoint_min_keypoints: 300          # fewer pass the threshold (a plain wall, a dark hall): the strongest peaks above
superpoint_keypoint_threshold_min: 0.0005  # this one make up 300, as ORB-SLAM's minThFAST; without it superpoint lost track on MH04_hard (docs/benchmarks.md, issue 15)
superpoint_nms_radius: 4
superpoint_subpixel: none      # none|quadratic|corner: corner (cv::cornerSubPix in superpoint_subpixel_window px of the network image) puts keypoints ~0.3 px from exact corners (1.9 px without), but one VIO run each was mixed: docs/benchmarks.md (issue 15)
superpoint_subpixel_window: 7
learned_ransac_model: homography
learned_ransac_method: ransac  # or magsac (OpenCV's USAC MAGSAC++): better inlier precision and faster on warped real pairs (docs/benchmarks.md, issue 15)
recovery_frames: 2
learned_stereo: 1
learned_klt_refine: 1          # KLT refines each matched position from the previous frame
learned_klt_max_px: 3.0
nn_precision: bf16             # SuperPoint convolutions in bfloat16: 1.7x faster extraction, ATE no worse (docs/notes/benchmarks-log.md); fp32 on CPUs without AVX512-BF16
learned_temporal_matcher: lightglue  # SuperVINS; klt = the KLT-first hybrid (what `--frontend hybrid` runs)
learned_stereo_matcher: klt    # right observations by KLT from the left tracks (VINS-Fusion): 1.5x cheaper, lower ATE than LightGlue stereo (docs/benchmarks.md)
learned_klt_continue: 1        # KLT follows tracks LightGlue missed: suite stereo median 2.21x -> 1.65x KLT, no loss on MH04_hard (docs/benchmarks.md, issue 15)

#optimization parameters
max_solver_time: 0.04
max_num_iterations: 8
keyframe_parallax: 10.0

g_norm: 9.81            # the simulator's gravity

estimate_td: 0          # simulated camera and IMU share one clock
td: 0.0
