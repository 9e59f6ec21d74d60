supervins_module(frontend
  SOURCES klt_feature_tracker.cpp frontend_config.cpp learned_tracker_config.cpp learned_extractor.cpp
          learned_feature_tracker.cpp stereo_klt_match.cpp klt_options.cpp anchored_tracks.cpp
  DEPS supervins::common supervins::types supervins::camera supervins::features supervins::nn opencv_core)
