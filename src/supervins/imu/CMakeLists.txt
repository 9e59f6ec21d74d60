supervins_module(imu
  SOURCES imu_preintegration.cpp
  DEPS supervins::common supervins::io)
