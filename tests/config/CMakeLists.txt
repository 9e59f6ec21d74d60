supervins_test(test_config
  SOURCES test_vins_camera_calib.cpp test_vins_config.cpp
  DEPS supervins::config)

if(SUPERVINS_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports -Wmaybe-uninitialized inside libstdc++'s <regex> (its NFA's std::function
  # members) under -fsanitize=address: a false positive, an error under -Werror (make test-sanitize).
  set_source_files_properties(test_vins_config.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
