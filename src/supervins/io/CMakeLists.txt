supervins_module(io
  SOURCES trajectory_io.cpp euroc_sensor_yaml.cpp euroc_dataset.cpp atomic_file.cpp camera_exposure.cpp
          pose_status.cpp dataset_source.cpp
  DEPS supervins::common opencv_core opencv_imgcodecs opencv_imgproc)
