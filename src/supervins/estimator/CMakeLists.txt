supervins_module(estimator
  SOURCES estimator_config.cpp estimator_options.cpp pose_manifold.cpp imu_factor.cpp reprojection_factors.cpp
    marginalization.cpp feature_manager.cpp visual_inertial_alignment.cpp window_sfm.cpp imu_buffer.cpp imu_stream.cpp
    window_state.cpp window_problem.cpp window_initialiser.cpp failure_monitor.cpp sliding_window_estimator.cpp
  DEPS supervins::common supervins::types supervins::io supervins::imu Ceres::ceres opencv_core opencv_calib3d)
