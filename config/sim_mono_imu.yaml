%YAML:1.0
# Simulated sequences (`supervins sim`, bench/suites/sim.yaml), monocular + IMU, classical (KLT)
# front end. The calibration is left out on purpose: cameras, extrinsics and IMU noise come from
# the sequence's own mav0/*/sensor.yaml, which the simulator writes from the rig it rendered
# (EuRoC's cam0/cam1 and ADIS16448 densities by default), so the config stays right when the
# simulated rig changes.
#   supervins run --dataset <sequence> --config config/sim_mono_imu.yaml --out traj.tum

imu: 1
num_of_cam: 1

estimate_extrinsic: 0   # the simulator's extrinsics are exact
multiple_thread: 1

#feature tracker parameters
max_cnt: 150
min_dist: 30
freq: 0
F_threshold: 1.0
show_track: 0
flow_back: 1
klt_anchor_refine: 0     # off in mono KLT: on the procedural 10 s half-resolution flight it delayed the monocular initialisation from 2.6 to 5.6 s (BagCommand test, found at the end of 2026-12-22); the mono figures in docs/benchmarks.md marked "with klt_anchor_refine" used 1

#optimization parameters
max_solver_time: 0.04
max_num_iterations: 8
keyframe_parallax: 10.0

g_norm: 9.81            # the simulator's gravity

estimate_td: 0          # simulated camera and IMU share one clock
td: 0.0
