supervins_test(test_config
  SOURCES test_vins_camera_calib.cpp test_vins_config.cpp
  DEPS supervins::config)
