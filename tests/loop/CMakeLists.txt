supervins_test(test_loop
  SOURCES synthetic_descriptors.cpp synthetic_scene.cpp
    test_kmeans.cpp test_vocabulary.cpp test_pose_graph.cpp test_loop_detection.cpp test_geometric_verifier.cpp
    test_loop_closure.cpp test_vocab_command.cpp test_learned_features.cpp test_run_loop.cpp
    test_compact_descriptors.cpp
  DEPS supervins::loop GTest::gmock opencv_imgcodecs opencv_imgproc opencv_calib3d)
