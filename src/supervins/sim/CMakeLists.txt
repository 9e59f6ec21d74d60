# The simulator: scenes, rendering, image formation, motion splines, IMU synthesis, and the
# EuRoC/ASL writer. OpenMP splits tiles and rows over the cores (deterministically).
find_package(OpenMP REQUIRED)
supervins_module(sim
  SOURCES
    auto_exposure.cpp body_motion.cpp camera_rays.cpp counter_rng.cpp frame_renderer.cpp image_formation.cpp
    imu_synthesizer.cpp lighting.cpp lightmap.cpp mipmapped_texture.cpp position_spline.cpp procedural_path.cpp
    renderer.cpp scene.cpp scene_builder.cpp semi_real.cpp sim_config.cpp simulator.cpp so3_spline.cpp
    texture_library.cpp
  DEPS supervins::common supervins::io supervins::camera Ceres::ceres OpenMP::OpenMP_CXX
    opencv_core opencv_imgproc opencv_imgcodecs)
# Where `motion.trajectory: euroc:NAME` looks when $SUPERVINS_SHARED is not set.
target_compile_definitions(supervins_sim PRIVATE SUPERVINS_DEFAULT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
