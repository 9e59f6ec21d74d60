# The plain value types that cross from one stage to the next and belong to neither side:
# FeatureFrame (front end -> estimator), FrameFeatures (front end -> loop closure). Header-only; both sides depend on it, not on each other.
add_library(supervins_types INTERFACE)
add_library(supervins::types ALIAS supervins_types)
target_include_directories(supervins_types INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(supervins_types INTERFACE supervins::common)
