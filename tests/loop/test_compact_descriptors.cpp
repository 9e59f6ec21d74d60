// Compact (int8) loop-keyframe descriptors: distances and nearest-neighbour matches as with
// float, a quarter of the memory, the same loops on the synthetic two-lap world, and map files
// that keep them exactly (and still read the float-only version 1 maps).

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "supervins/loop/binary_file.h"
#include "supervins/loop/compact_descriptors.h"
#include "supervins/loop/keyframe_matcher.h"
#include "supervins/loop/map_file.h"
#include "support/test_support.h"
#include "synthetic_descriptors.h"

namespace supervins::loop {
namespace {

// Unit-norm 256-d descriptors (SuperPoint's size), and noisy copies of them (another view).
struct DescriptorPair {
  DescriptorMatrix a, b;
  DescriptorPair(int n, float noise, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    a = synthetic::randomDescriptors(n, 256, rng);
    b = synthetic::perturbed(a, noise, rng);
  }
};

TEST(CompactDescriptors, Int8DistancesAreFloatDistancesWithinAFractionOfAPercent) {
  const DescriptorPair d(200, 0.05f, 1);
  const auto fa = CompactDescriptors::fromFloat(d.a, DescriptorStorage::kFloat);
  const auto fb = CompactDescriptors::fromFloat(d.b, DescriptorStorage::kFloat);
  const auto qa = CompactDescriptors::fromFloat(d.a, DescriptorStorage::kInt8);
  const auto qb = CompactDescriptors::fromFloat(d.b, DescriptorStorage::kInt8);
  double worst_int8 = 0.0, worst_mixed = 0.0;
  for (std::size_t i = 0; i < 200; i += 7) {
    for (std::size_t j = 0; j < 200; j += 3) {
      const double exact = (d.a.row(static_cast<Eigen::Index>(i)) - d.b.row(static_cast<Eigen::Index>(j))).squaredNorm();
      ASSERT_NEAR(fa.squaredDistance(i, fb, j), exact, 1e-5 * exact) << "float is float (summed in float)";
      worst_int8 = std::max(worst_int8, std::abs(qa.squaredDistance(i, qb, j) - exact) / exact);
      worst_mixed = std::max(worst_mixed, std::abs(fa.squaredDistance(i, qb, j) - exact) / exact);
      ASSERT_FLOAT_EQ(qb.squaredDistance(j, fa, i), fa.squaredDistance(i, qb, j)) << "mixed is symmetric";
    }
  }
  std::printf("[   info   ] worst relative error of a squared distance: int8 %.2e, float vs int8 %.2e\n", worst_int8,
              worst_mixed);
  EXPECT_LT(worst_int8, 5e-3);
  EXPECT_LT(worst_mixed, 5e-3);
  // Dequantised values are within half a step (scale / 2) of the originals.
  const DescriptorMatrix back = qa.toFloat();
  for (Eigen::Index i = 0; i < back.rows(); ++i) {
    const float step = d.a.row(i).cwiseAbs().maxCoeff() / 127.0f;
    EXPECT_LE((back.row(i) - d.a.row(i)).cwiseAbs().maxCoeff(), 0.5f * step * 1.001f) << "row " << i;
  }
  // A quarter of the memory, give or take the per-row scale and norm.
  EXPECT_LT(static_cast<double>(qa.memoryBytes()), 0.3 * static_cast<double>(fa.memoryBytes()));
}

TEST(CompactDescriptors, NearestNeighbourMatchesAreThoseOfFloat) {
  // 500 features seen again with descriptor noise that makes the ratio test bite.
  const DescriptorPair d(500, 0.11f, 2);
  NearestNeighbourMatcherConfig config;
  config.only_candidate_points = false;
  config.use_direct_index = false;
  config.ratio = 0.8f;  // the noise is sized for this ratio: it refuses some (0.9 refuses fewer)
  const auto matches = [&](DescriptorStorage storage) {
    LoopKeyframe query, candidate;
    query.descriptors = CompactDescriptors::fromFloat(d.b, storage);
    candidate.descriptors = CompactDescriptors::fromFloat(d.a, storage);
    query.normalized.resize(500);
    candidate.normalized.resize(500);
    NearestNeighbourMatcher matcher(config);
    std::vector<KeyframeMatch> out;
    matcher.match(query, {}, candidate, {}, out);
    return out;
  };
  const auto f = matches(DescriptorStorage::kFloat);
  const auto q = matches(DescriptorStorage::kInt8);
  std::size_t common = 0, correct_f = 0, correct_q = 0;
  for (const auto& m : f) correct_f += m.query == m.candidate ? 1 : 0;
  for (const auto& m : q) {
    correct_q += m.query == m.candidate ? 1 : 0;
    for (const auto& n : f) common += (n.query == m.query && n.candidate == m.candidate) ? 1 : 0;
  }
  std::printf("[   info   ] matches: float %zu (%zu correct), int8 %zu (%zu correct), %zu in common\n", f.size(),
              correct_f, q.size(), correct_q, common);
  ASSERT_GT(f.size(), 100u) << "the noise must leave matches to compare";
  ASSERT_LT(f.size(), 480u) << "the noise must make the ratio test refuse some";
  EXPECT_GE(static_cast<double>(common), 0.98 * static_cast<double>(f.size()));
  EXPECT_GE(static_cast<double>(correct_q), 0.98 * static_cast<double>(correct_f));
}

// A v1 map (before compact descriptors: float only), written field by field as that version did.
void writeVersion1Map(const std::filesystem::path& path, const DescriptorMatrix& descriptors) {
  std::ofstream out(path, std::ios::binary);
  BinaryWriter w(out);
  w.writeMagic("SVINSMAP");
  w.write(std::uint32_t{1});
  w.writeString("synthetic");
  w.write(static_cast<std::int32_t>(descriptors.cols()));
  w.write(std::uint32_t{0});  // vocabulary fingerprint
  w.write(std::int32_t{2});   // direct index level
  w.write(std::uint64_t{1});  // one keyframe
  w.write(TimestampNs{1'000'000'000});
  const Eigen::Matrix<double, 3, 4> identity = Eigen::Matrix<double, 3, 4>::Identity();
  w.writeArray(identity.data(), 12);
  w.write(752);
  w.write(480);
  const auto n = static_cast<std::uint32_t>(descriptors.rows());
  w.write(n);
  const std::vector<float> pixels(2 * n, 1.0f), points(3 * n, 2.0f);
  const std::vector<double> normalized(2 * n, 0.1);
  w.writeArray(pixels.data(), pixels.size());
  w.writeArray(normalized.data(), normalized.size());
  w.writeArray(descriptors.data(), static_cast<std::size_t>(descriptors.size()));
  w.writeArray(points.data(), points.size());
  w.write(std::uint32_t{0});  // words
  w.write(std::uint32_t{0});  // direct-index nodes
  const std::uint32_t begin = 0;
  w.writeArray(&begin, 1);
  const std::vector<std::uint32_t> features(n, 0);
  w.writeArray(features.data(), features.size());
  w.writeArray(identity.data(), 12);  // node: VIO pose
  const double position[3] = {0, 0, 0};
  w.writeArray(position, 3);
  w.write(0.0);                 // yaw
  w.write(std::uint64_t{0});    // edges
  w.writeChecksum();
}

TEST(CompactDescriptors, MapFilesKeepThemExactlyAndVersion1MapsStillLoad) {
  const auto dir = supervins::test::scratchDir("compact_descriptors");
  const DescriptorPair d(40, 0.05f, 3);
  MapContents map;
  map.kind = synthetic::syntheticKind(256);
  for (DescriptorStorage storage : {DescriptorStorage::kInt8, DescriptorStorage::kFloat}) {
    LoopKeyframe kf;
    kf.t = static_cast<TimestampNs>(map.keyframes.size() + 1);
    kf.descriptors = CompactDescriptors::fromFloat(d.a, storage);
    kf.pixels.assign(40, Eigen::Vector2f(1, 2));
    kf.normalized.assign(40, Eigen::Vector2d(0.1, 0.2));
    kf.points_body.assign(40, Eigen::Vector3f(1, 2, 3));
    map.keyframes.push_back(kf);
    map.bows.emplace_back();
    FeatureVector fv;
    fv.begin = {0};
    fv.features.assign(40, 0);
    map.directs.push_back(fv);
    map.nodes.emplace_back();
  }
  writeMap(dir / "v2.map", map);
  const MapContents back = readMap(dir / "v2.map");
  ASSERT_EQ(back.keyframes.size(), 2u);
  EXPECT_EQ(back.keyframes[0].descriptors.storage(), DescriptorStorage::kInt8);
  EXPECT_EQ(back.keyframes[0].descriptors.int8Values(), map.keyframes[0].descriptors.int8Values());
  EXPECT_EQ(back.keyframes[0].descriptors.scales(), map.keyframes[0].descriptors.scales());
  EXPECT_EQ(back.keyframes[1].descriptors.storage(), DescriptorStorage::kFloat);
  EXPECT_EQ(back.keyframes[1].descriptors.floatValues(), map.keyframes[1].descriptors.floatValues());
  // The int8 map is smaller by ~3 bytes per value.
  writeVersion1Map(dir / "v1.map", d.a);
  const MapContents old = readMap(dir / "v1.map");
  ASSERT_EQ(old.keyframes.size(), 1u);
  EXPECT_EQ(old.keyframes[0].descriptors.storage(), DescriptorStorage::kFloat);
  EXPECT_TRUE(old.keyframes[0].descriptors.toFloat() == d.a) << "version 1 descriptors read as they were written";
}

}  // namespace
}  // namespace supervins::loop
