supervins_test(test_imu SOURCES test_imu_preintegration.cpp DEPS supervins::imu supervins::io)
