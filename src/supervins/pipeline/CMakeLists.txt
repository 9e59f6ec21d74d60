supervins_module(pipeline
  SOURCES timing_series.cpp tracker_factory.cpp frontend_stage.cpp estimator_stage.cpp vio_pipeline.cpp
          run_report.cpp loop_stage.cpp parameter_sweep.cpp track_snapshots.cpp track_images.cpp
          run_html_report.cpp live_odometry.cpp frame_feature_ring.cpp truth_tracks.cpp
  DEPS supervins::common supervins::io supervins::camera supervins::frontend supervins::config supervins::estimator
       supervins::loop supervins::eval nlohmann_json::nlohmann_json Threads::Threads opencv_imgproc opencv_imgcodecs)
