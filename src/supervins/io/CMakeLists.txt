supervins_module(io
  SOURCES trajectory_io.cpp euroc_sensor_yaml.cpp euroc_dataset.cpp atomic_file.cpp camera_exposure.cpp
          file_fingerprint.cpp output_path.cpp
  DEPS supervins::common opencv_core opencv_imgcodecs OpenSSL::Crypto)
