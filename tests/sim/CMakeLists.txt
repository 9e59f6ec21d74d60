supervins_test(test_sim
  SOURCES test_splines.cpp test_imu_synthesis.cpp test_rendering.cpp test_presets.cpp test_sim_command.cpp
    test_lighting.cpp test_semi_real.cpp
  DEPS supervins::sim supervins::io
  LABELS sim)  # ctest -L sim (the test names are gtest's, without the word sim)
# The command tests run the built binary.
add_dependencies(test_sim supervins)
