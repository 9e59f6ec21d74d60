supervins_module(common
  SOURCES time.cpp text_file.cpp error.cpp yaml_file.cpp bounds.cpp retain_freed_memory.cpp
  DEPS Eigen3::Eigen spdlog::spdlog fmt::fmt yaml-cpp)
