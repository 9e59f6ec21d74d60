supervins_test(test_estimator_factors SOURCES test_factors.cpp DEPS supervins::estimator)
supervins_test(test_sliding_window SOURCES test_sliding_window.cpp DEPS supervins::estimator)
supervins_test(test_initialisation SOURCES test_initialisation.cpp DEPS supervins::estimator)
supervins_test(test_imu_faults SOURCES test_imu_faults.cpp DEPS supervins::estimator)
