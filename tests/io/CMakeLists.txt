supervins_test(test_io
  SOURCES test_trajectory_io.cpp test_euroc_dataset.cpp test_euroc_bad_input.cpp test_atomic_file.cpp euroc_fixture.cpp
  DEPS supervins::io opencv_imgcodecs)
