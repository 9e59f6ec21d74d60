supervins_test(test_common SOURCES test_time.cpp test_text_file.cpp test_yaml_file.cpp test_so3.cpp DEPS supervins::common)
