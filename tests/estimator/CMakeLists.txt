supervins_test(test_estimator_factors SOURCES test_factors.cpp DEPS supervins::estimator)
