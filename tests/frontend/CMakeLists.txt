supervins_test(test_frontend
  SOURCES synthetic_images.cpp test_spread_mask.cpp test_fundamental_ransac.cpp test_stereo_epipolar_check.cpp
          test_klt_feature_tracker.cpp test_anchor_patch_refiner.cpp
  DEPS supervins::frontend supervins::features supervins::camera opencv_imgproc)
supervins_test(test_learned_frontend
  SOURCES synthetic_images.cpp test_learned_feature_tracker.cpp
  DEPS supervins::frontend supervins::features supervins::camera opencv_imgproc)
