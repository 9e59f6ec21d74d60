supervins_module(estimator
  SOURCES estimator_config.cpp sliding_window_estimator.cpp
  DEPS supervins::common supervins::io Ceres::ceres opencv_core opencv_calib3d)
