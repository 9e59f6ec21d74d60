supervins_test(test_common SOURCES test_time.cpp test_option_table.cpp test_text_file.cpp test_yaml_file.cpp test_so3.cpp test_retain_freed_memory.cpp DEPS supervins::common)
