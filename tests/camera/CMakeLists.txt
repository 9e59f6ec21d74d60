supervins_test(test_camera SOURCES test_camera_models.cpp DEPS supervins::camera)
