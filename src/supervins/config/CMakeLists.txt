supervins_module(config
  SOURCES vins_camera_calib.cpp vins_config.cpp config_summary.cpp
  DEPS supervins::common supervins::io supervins::frontend supervins::estimator)
