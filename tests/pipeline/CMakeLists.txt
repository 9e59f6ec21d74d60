supervins_test(test_pipeline
  SOURCES test_bounded_queue.cpp test_timing_series.cpp test_frontend_stage.cpp test_run_command.cpp
          test_sweep_command.cpp test_learned_end_to_end.cpp test_run_report.cpp test_live_odometry.cpp
          test_loop_frontend_features.cpp test_truth_tracks.cpp
  DEPS supervins::pipeline supervins::eval supervins::sim)
# The command-line tests run the built `supervins`.
add_dependencies(test_pipeline supervins)

if(SUPERVINS_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # As tests/config/CMakeLists.txt: GCC 12's -Wmaybe-uninitialized misfires inside <regex> under ASan.
  set_source_files_properties(test_run_command.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
