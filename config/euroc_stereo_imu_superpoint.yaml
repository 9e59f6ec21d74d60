%YAML:1.0
# euroc_stereo_imu.yaml with the learned front end's settings (supervins run --frontend superpoint).
# EuRoC MAV, stereo + IMU, classical (KLT) front end. VINS-Fusion's EuRoC settings with the
# EuRoC calibration: `supervins run --dataset <EuRoC sequence> --config config/euroc_stereo_imu.yaml`.

#common parameters
imu: 1
num_of_cam: 2

cam0_calib: "euroc_cam0_pinhole.yaml"
cam1_calib: "euroc_cam1_pinhole.yaml"
image_width: 752
image_height: 480

# Extrinsic parameter between IMU and Camera (p_imu = body_T_cam * p_cam).
estimate_extrinsic: 0   # 0: trust body_T_cam; 1: refine it online (2 is refused: docs/benchmarks.md)

body_T_cam0: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
           0.999557249008, 0.0149672133247, 0.025715529948,  -0.064676986768,
           -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
           0, 0, 0, 1]

body_T_cam1: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
           0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024,
          -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
          0, 0, 0, 1]

multiple_thread: 1

#feature tracker parameters
max_cnt: 150            # max feature number in feature tracking
min_dist: 20            # the mask radius r of the matching enhancement [px]
freq: 0                 # at most this many frames per second to the estimator; 0 = every frame
F_threshold: 1.0        # ransac threshold [px]
show_track: 0
flow_back: 1            # forward and backward optical flow
klt_anchor_refine: 1          # KLT-carried and KLT-refined tracks aligned with their first patch (docs/benchmarks.md, issue 21)
# learned front end (SuperVINS keys): the project's own weights, see models/MODEL_CARD.md
extractor_weight_path: "../models/superpoint_supervins.safetensors"
matcher_weight_path: "../models/lightglue_supervins.safetensors"
matche_score_threshold: 0.2   # LightGlue match probability (SuperVINS key)
ransacReprojThreshold: 3.0    # matching-enhancement RANSAC threshold [px of a 460 px focal length]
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
max_solver_time: 0.04   # max solver time per window solve [s]
max_num_iterations: 8   # max solver iterations per window solve
keyframe_parallax: 10.0 # keyframe selection threshold [px]

#imu parameters (per-sample standard deviations, VINS-Fusion's EuRoC values)
acc_n: 0.1
gyr_n: 0.01
acc_w: 0.001
gyr_w: 0.0001
g_norm: 9.81007

#unsynchronization parameters
estimate_td: 0          # online estimate time offset between camera and imu
td: 0.0                 # image clock + td = IMU clock [s]
