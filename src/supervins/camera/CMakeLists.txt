supervins_module(camera
  SOURCES pinhole_radtan.cpp pinhole_equidistant.cpp camera_factory.cpp
  DEPS supervins::common supervins::io)
