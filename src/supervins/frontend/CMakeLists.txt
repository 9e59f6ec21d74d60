supervins_module(frontend
  SOURCES klt_feature_tracker.cpp frontend_config.cpp
  DEPS supervins::common supervins::camera supervins::features opencv_core)
