#include "supervins/loop/map_file.h"

#include <cmath>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "supervins/loop/binary_file.h"

namespace supervins::loop {

namespace {

constexpr std::string_view kMagic = "SVINSMAP";
// Version 2 stores each keyframe's descriptors as float or int8 + scales (compact_descriptors.h);
// version 1 (always float) is still read.
constexpr std::uint32_t kVersion = 2;
constexpr std::uint32_t kOldestVersion = 1;
// Sanity limits: a count beyond them means a garbled file, not a big map.
constexpr std::uint64_t kMaxKeyframes = 10'000'000;
constexpr std::uint32_t kMaxFeatures = 1'000'000;

// Fixed-size Eigen vectors are not trivially copyable by the standard's rules, but a vector of
// them is a plain packed array of scalars.
static_assert(sizeof(Eigen::Vector2f) == 8 && sizeof(Eigen::Vector2d) == 16 && sizeof(Eigen::Vector3f) == 12);
template <typename V>
typename V::Scalar* scalars(std::vector<V>& v) {
  return reinterpret_cast<typename V::Scalar*>(v.data());
}
template <typename V>
const typename V::Scalar* scalars(const std::vector<V>& v) {
  return reinterpret_cast<const typename V::Scalar*>(v.data());
}

void writeIsometry(BinaryWriter& w, const Eigen::Isometry3d& T) {
  const Eigen::Matrix<double, 3, 4> m = T.matrix().topRows<3>();
  w.writeArray(m.data(), 12);
}

Eigen::Isometry3d readIsometry(BinaryReader& r, std::string_view field) {
  Eigen::Matrix<double, 3, 4> m;
  r.readArray(m.data(), 12, field);
  if (!m.allFinite()) r.fail(fmt::format("garbled map file: {} is not finite", field));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix().topRows<3>() = m;
  return T;
}

}  // namespace

void writeMap(const std::filesystem::path& path, const MapContents& map) {
  writeFileAtomically(path, [&](std::ostream& out) {
    BinaryWriter w(out);
    w.writeMagic(kMagic);
    w.write(kVersion);
    w.writeString(map.kind.extractor);
    w.write(static_cast<std::int32_t>(map.kind.dimension));
    w.write(map.vocabulary_fingerprint);
    w.write(static_cast<std::int32_t>(map.direct_index_level));
    w.write(static_cast<std::uint64_t>(map.keyframes.size()));
    for (std::size_t k = 0; k < map.keyframes.size(); ++k) {
      const LoopKeyframe& kf = map.keyframes[k];
      const PoseGraphNode& node = map.nodes[k];
      w.write(kf.t);
      writeIsometry(w, kf.T_body_cam);
      w.write(kf.image_size.x());
      w.write(kf.image_size.y());
      w.write(static_cast<std::uint32_t>(kf.size()));
      w.writeArray(scalars(kf.pixels), 2 * kf.pixels.size());
      w.writeArray(scalars(kf.normalized), 2 * kf.normalized.size());
      w.write(static_cast<std::uint8_t>(kf.descriptors.storage()));
      if (kf.descriptors.storage() == DescriptorStorage::kFloat) {
        w.writeArray(kf.descriptors.floatValues().data(), kf.descriptors.floatValues().size());
      } else {
        w.writeArray(kf.descriptors.int8Values().data(), kf.descriptors.int8Values().size());
        w.writeArray(kf.descriptors.scales().data(), kf.descriptors.scales().size());
      }
      w.writeArray(scalars(kf.points_body), 3 * kf.points_body.size());
      const BowVector& bow = map.bows[k];
      w.write(static_cast<std::uint32_t>(bow.size()));
      w.writeArray(bow.data(), bow.size());
      const FeatureVector& fv = map.directs[k];
      w.write(static_cast<std::uint32_t>(fv.nodes.size()));
      w.writeArray(fv.nodes.data(), fv.nodes.size());
      w.writeArray(fv.begin.data(), fv.begin.size());
      w.writeArray(fv.features.data(), fv.features.size());
      writeIsometry(w, node.T_world_body_vio);
      w.writeArray(node.position.data(), 3);
      w.write(node.yaw);
    }
    w.write(static_cast<std::uint64_t>(map.edges.size()));
    for (const PoseGraphEdge& e : map.edges) {
      w.write(e.from);
      w.write(e.to);
      w.writeArray(e.relative_position.data(), 3);
      w.write(e.relative_yaw);
      w.write(static_cast<std::uint8_t>(e.loop ? 1 : 0));
    }
    w.writeChecksum();
  });
}

MapContents readMap(const std::filesystem::path& path) {
  BinaryReader r(path, "map");
  if (!r.readMagic(kMagic)) throw InputError(path.string(), 0, "not a SuperVINS map file");
  const auto version = r.read<std::uint32_t>("format version");
  if (version < kOldestVersion || version > kVersion) {
    r.fail(fmt::format("map format version {} is not supported (this build reads versions {} to {})", version,
                       kOldestVersion, kVersion));
  }
  MapContents map;
  map.kind.extractor = r.readString("extractor name", 64);
  map.kind.dimension = r.read<std::int32_t>("dimension");
  if (map.kind.dimension < 1 || map.kind.dimension > 4096)
    r.fail(fmt::format("garbled map file: dimension {}", map.kind.dimension));
  map.vocabulary_fingerprint = r.read<std::uint32_t>("vocabulary fingerprint");
  map.direct_index_level = r.read<std::int32_t>("direct index level");
  const auto count = r.read<std::uint64_t>("keyframe count");
  if (count > kMaxKeyframes) r.fail(fmt::format("garbled map file: {} keyframes", count));
  const auto dim = static_cast<std::size_t>(map.kind.dimension);
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::string where = fmt::format("keyframe {}", k);
    LoopKeyframe kf;
    kf.index = static_cast<KeyframeIndex>(k);
    kf.session = 0;
    kf.t = r.read<TimestampNs>(where);
    kf.T_body_cam = readIsometry(r, where);
    kf.image_size.x() = r.read<int>(where);
    kf.image_size.y() = r.read<int>(where);
    const auto n = r.read<std::uint32_t>(where);
    if (n > kMaxFeatures) r.fail(fmt::format("garbled map file: {} has {} features", where, n));
    r.requireRemaining(std::uint64_t{n} * (8 + 16 + 12), fmt::format("{} features of {}", n, where));
    kf.pixels.resize(n);
    kf.normalized.resize(n);
    kf.points_body.resize(n);
    r.readArray(scalars(kf.pixels), 2 * std::size_t{n}, where);
    r.readArray(scalars(kf.normalized), 2 * std::size_t{n}, where);
    const auto storage = version == 1 ? std::uint8_t{0} : r.read<std::uint8_t>(where);
    if (storage == static_cast<std::uint8_t>(DescriptorStorage::kFloat)) {
      r.requireRemaining(std::uint64_t{n} * 4 * dim, fmt::format("{} descriptors of {}", n, where));
      DescriptorMatrix floats(n, map.kind.dimension);
      r.readArray(floats.data(), n * dim, where);
      if (!floats.allFinite()) r.fail(fmt::format("garbled map file: descriptors of {} are not finite", where));
      kf.descriptors = CompactDescriptors::fromFloat(floats, DescriptorStorage::kFloat);
    } else if (storage == static_cast<std::uint8_t>(DescriptorStorage::kInt8)) {
      r.requireRemaining(std::uint64_t{n} * (dim + 4), fmt::format("{} descriptors of {}", n, where));
      std::vector<std::int8_t> values(n * dim);
      std::vector<float> scales(n);
      r.readArray(values.data(), values.size(), where);
      r.readArray(scales.data(), scales.size(), where);
      for (float s : scales) {
        if (!std::isfinite(s) || s < 0.0f) r.fail(fmt::format("garbled map file: descriptor scale of {}", where));
      }
      kf.descriptors = CompactDescriptors::fromInt8(std::move(values), std::move(scales), map.kind.dimension);
    } else {
      r.fail(fmt::format("garbled map file: descriptor storage {} of {}", storage, where));
    }
    r.readArray(scalars(kf.points_body), 3 * std::size_t{n}, where);

    // The count is checked before anything is allocated for it: a garbled count (up to 2^32)
    // would otherwise ask for tens of GB (found by fuzz/fuzz_binary_files).
    const auto words = r.read<std::uint32_t>(where);
    if (words > n) r.fail(fmt::format("garbled map file: {} has more words than features", where));
    r.requireRemaining(std::uint64_t{words} * sizeof(BowEntry), fmt::format("{} words of {}", words, where));
    BowVector bow(words);
    r.readArray(bow.data(), bow.size(), where);
    FeatureVector fv;
    const auto groups = r.read<std::uint32_t>(where);
    if (groups > n) r.fail(fmt::format("garbled map file: {} has more direct-index nodes than features", where));
    fv.nodes.resize(groups);
    fv.begin.resize(groups + 1);
    fv.features.resize(n);
    r.readArray(fv.nodes.data(), groups, where);
    r.readArray(fv.begin.data(), groups + 1, where);
    r.readArray(fv.features.data(), n, where);
    for (std::uint32_t g = 0; g < groups; ++g) {
      if (fv.begin[g] > fv.begin[g + 1] || fv.begin[g + 1] > n)
        r.fail(fmt::format("garbled map file: direct index of {}", where));
    }
    for (const std::uint32_t f : fv.features) {
      if (f >= n) r.fail(fmt::format("garbled map file: direct index of {}", where));
    }

    PoseGraphNode node;
    node.t = kf.t;
    node.session = 0;
    node.fixed = true;
    node.T_world_body_vio = readIsometry(r, where);
    r.readArray(node.position.data(), 3, where);
    node.yaw = r.read<double>(where);
    const YawPitchRoll ypr = yawPitchRoll(node.T_world_body_vio.linear());
    node.pitch = ypr.pitch;
    node.roll = ypr.roll;
    map.keyframes.push_back(std::move(kf));
    map.bows.push_back(std::move(bow));
    map.directs.push_back(std::move(fv));
    map.nodes.push_back(node);
  }
  const auto edges = r.read<std::uint64_t>("edge count");
  if (edges > 64 * kMaxKeyframes) r.fail(fmt::format("garbled map file: {} edges", edges));
  r.requireRemaining(edges * (4 + 4 + 24 + 8 + 1), fmt::format("{} pose-graph edges", edges));
  for (std::uint64_t i = 0; i < edges; ++i) {
    PoseGraphEdge e;
    e.from = r.read<NodeIndex>("edge");
    e.to = r.read<NodeIndex>("edge");
    r.readArray(e.relative_position.data(), 3, "edge");
    e.relative_yaw = r.read<double>("edge");
    e.loop = r.read<std::uint8_t>("edge") != 0;
    if (e.from >= count || e.to >= count) r.fail(fmt::format("garbled map file: edge {} joins missing keyframes", i));
    map.edges.push_back(e);
  }
  r.verifyChecksumAndEnd();
  return map;
}

}  // namespace supervins::loop
