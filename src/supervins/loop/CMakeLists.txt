# Loop closure: bag-of-words vocabulary, keyframe database, loop detection and verification,
# 4-DoF pose graph, maps; SuperPoint/LightGlue from nn/ as descriptor source and matcher. zlib provides the CRC-32 of the binary files.
find_package(ZLIB REQUIRED)
supervins_module(loop
  SOURCES
    binary_file.cpp quantized_descriptor.cpp compact_descriptors.cpp kmeans.cpp bow_vector.cpp training_set.cpp
    vocabulary.cpp vocabulary_io.cpp vocabulary_trainer.cpp
    keyframe_database.cpp loop_detector.cpp loop_keyframe.cpp keyframe_matcher.cpp geometric_verifier.cpp
    pose_graph.cpp map_file.cpp loop_closure.cpp loop_output.cpp descriptor_extractor.cpp lightglue_keyframe_matcher.cpp
    shipped_models.cpp keyframe_thinning.cpp
  DEPS supervins::common supervins::io supervins::nn Ceres::ceres opencv_core opencv_calib3d opencv_features2d ZLIB::ZLIB)
# The shipped vocabulary and weights (models/) are found in the source tree.
target_compile_definitions(supervins_loop PRIVATE SUPERVINS_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
