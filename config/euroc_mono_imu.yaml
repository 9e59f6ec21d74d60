%YAML:1.0
# EuRoC MAV, monocular + IMU, classical (KLT) front end. VINS-Fusion's EuRoC settings with the
# EuRoC calibration: `supervins run --dataset <EuRoC sequence> --config config/euroc_mono_imu.yaml`.

#common parameters
imu: 1
num_of_cam: 1

cam0_calib: "euroc_cam0_pinhole.yaml"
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

multiple_thread: 1

#feature tracker parameters
max_cnt: 150            # max feature number in feature tracking
min_dist: 30            # min distance between two features [px]
freq: 0                 # at most this many frames per second to the estimator; 0 = every frame
F_threshold: 1.0        # ransac threshold [px]
show_track: 0
flow_back: 1            # forward and backward optical flow
klt_anchor_refine: 0     # off in mono KLT: on the procedural 10 s half-resolution flight it delayed the monocular initialisation from 2.6 to 5.6 s (BagCommand test, found at the end of 2026-12-22); the mono figures in docs/benchmarks.md marked "with klt_anchor_refine" used 1
# learned front end (SuperVINS keys): the project's own weights, see models/MODEL_CARD.md
extractor_weight_path: "../models/superpoint_supervins.safetensors"
matcher_weight_path: "../models/lightglue_supervins.safetensors"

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
