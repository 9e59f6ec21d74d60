#pragma once
// Map files: everything loop closure needs to relocalise a later run into this one: the
// keyframes (features, descriptors, 3D points), their bags of words and direct index, and the
// pose graph. Versioned binary with a CRC, the descriptor kind and the fingerprint of the
// vocabulary that indexed it: a map made with another extractor is refused, one indexed by
// another vocabulary of the same kind is re-indexed on load.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "supervins/loop/bow_vector.h"
#include "supervins/loop/descriptor_kind.h"
#include "supervins/loop/loop_keyframe.h"
#include "supervins/loop/pose_graph.h"

namespace supervins::loop {

struct MapContents {
  DescriptorKind kind;
  std::uint32_t vocabulary_fingerprint = 0;
  int direct_index_level = 0;
  std::vector<LoopKeyframe> keyframes;
  std::vector<BowVector> bows;
  std::vector<FeatureVector> directs;
  /// One per keyframe, same order.
  std::vector<PoseGraphNode> nodes;
  std::vector<PoseGraphEdge> edges;
};

/// Written atomically. Throws InputError when it cannot be written.
void writeMap(const std::filesystem::path& path, const MapContents& map);
/// Throws InputError for a missing, truncated, garbled or corrupted file.
MapContents readMap(const std::filesystem::path& path);

}  // namespace supervins::loop
