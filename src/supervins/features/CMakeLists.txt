supervins_module(features
  SOURCES image_pyramid.cpp pyramidal_klt.cpp spread_mask.cpp shi_tomasi_detector.cpp fundamental_ransac.cpp
          stereo_epipolar_check.cpp homography_ransac.cpp anchor_patch_refiner.cpp
  DEPS supervins::common opencv_core opencv_imgproc opencv_video opencv_calib3d)
