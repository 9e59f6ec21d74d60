%YAML:1.0
# EuRoC MAV, stereo + IMU, the KLT-first hybrid front end: euroc_stereo_imu_superpoint.yaml
# (the project's SuperPoint + LightGlue) with KLT carrying the tracks between frames
# (learned_temporal_matcher: klt) and the networks at 564 px (learned_long_side), the setting
# measured in docs/benchmarks.md ("The KLT-first hybrid").
#   supervins run --frontend hybrid --dataset <sequence> --config config/euroc_stereo_imu_hybrid.yaml --out traj.tum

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
learned_stereo_matcher: klt    # right observations by KLT from the left tracks (VINS-Fusion): 1.5x cheaper, lower ATE than LightGlue stereo (docs/benchmarks.md)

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
