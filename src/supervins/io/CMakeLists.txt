supervins_module(io
  SOURCES trajectory_io.cpp euroc_sensor_yaml.cpp camera_calibration_check.cpp euroc_dataset.cpp atomic_file.cpp camera_exposure.cpp
          pose_status.cpp file_fingerprint.cpp dataset_source.cpp
  DEPS supervins::common opencv_core opencv_imgcodecs opencv_imgproc OpenSSL::Crypto)
