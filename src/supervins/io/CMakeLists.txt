supervins_module(io
  SOURCES trajectory_io.cpp euroc_sensor_yaml.cpp camera_calibration_check.cpp euroc_dataset.cpp atomic_file.cpp camera_exposure.cpp
          pose_status.cpp file_fingerprint.cpp
  DEPS supervins::common opencv_core opencv_imgcodecs OpenSSL::Crypto)
