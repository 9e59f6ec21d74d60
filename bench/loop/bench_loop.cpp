// Loop-closure micro-benchmarks: vocabulary load time up to a million words, bag-of-words
// transform per keyframe, database query time against database size (and memory), geometric
// verification, pose-graph optimisation, and vocabulary training.
//
// Vocabularies for load/transform timing are random trees of the right shape (k = 10, L
// levels, 256-d): their timing depends on the sizes only, and a real million-word vocabulary
// would need a million-descriptor training run first.

#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>

#include <benchmark/benchmark.h>

#include "supervins/loop/geometric_verifier.h"
#include "supervins/loop/keyframe_database.h"
#include "supervins/loop/keyframe_matcher.h"
#include "supervins/loop/loop_detector.h"
#include "supervins/loop/pose_graph.h"
#include "supervins/loop/quantized_descriptor.h"
#include "supervins/loop/vocabulary.h"
#include "supervins/loop/vocabulary_trainer.h"

namespace supervins::loop {
namespace {

constexpr int kDim = 256;

DescriptorMatrix randomDescriptors(int n, int dim, std::mt19937_64& rng) {
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  DescriptorMatrix d(n, dim);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < dim; ++j) d(i, j) = gauss(rng);
    d.row(i).normalize();
  }
  return d;
}

// A complete k-ary tree of depth `levels` with random int8 centroids.
VocabularyTree randomTree(int levels, int k = 10, int dim = kDim) {
  VocabularyTree t;
  t.kind = {"superpoint", dim};
  t.branching = k;
  t.levels = levels;
  std::size_t nodes = 0, level_size = 1, inner = 0;
  for (int l = 0; l <= levels; ++l) {
    nodes += level_size;
    if (l < levels) inner += level_size;
    level_size *= static_cast<std::size_t>(k);
  }
  const std::size_t words = nodes - inner;
  t.first_child.assign(nodes, 0);
  t.child_count.assign(nodes, 0);
  t.word_of_node.assign(nodes, kNoWord);
  t.centroid_scale.assign(nodes, 0.0f);
  t.centroid_squared_norm.assign(nodes, 0.0f);
  t.centroids.resize(nodes * static_cast<std::size_t>(dim));
  t.word_weight.assign(words, 1.0f);
  t.node_of_word.assign(words, 0);
  for (std::size_t i = 0; i < inner; ++i) {
    t.first_child[i] = static_cast<std::uint32_t>(1 + i * static_cast<std::size_t>(k));
    t.child_count[i] = static_cast<std::uint32_t>(k);
  }
  for (std::size_t i = inner, w = 0; i < nodes; ++i, ++w) {
    t.word_of_node[i] = static_cast<std::uint32_t>(w);
    t.node_of_word[w] = static_cast<std::uint32_t>(i);
  }
  std::mt19937_64 rng(1);
  for (std::size_t i = 0; i < t.centroids.size(); i += 8) {
    const std::uint64_t r = rng();
    for (std::size_t b = 0; b < 8 && i + b < t.centroids.size(); ++b) {
      t.centroids[i + b] = static_cast<std::int8_t>(static_cast<int>((r >> (8 * b)) & 0xff) % 255 - 127);
    }
  }
  for (std::size_t i = 1; i < nodes; ++i) {
    t.centroid_scale[i] = 0.3f / 127.0f;
    t.centroid_squared_norm[i] =
        quantizedSquaredNorm(t.centroids.data() + i * static_cast<std::size_t>(dim), t.centroid_scale[i], dim);
  }
  return t;
}

std::filesystem::path vocabularyFile(int levels) {
  const auto path =
      std::filesystem::temp_directory_path() / ("supervins_bench_voc_L" + std::to_string(levels) + ".bin");
  if (!std::filesystem::exists(path)) Vocabulary(randomTree(levels)).save(path);
  return path;
}

void BM_VocabularyLoad(benchmark::State& state) {
  const auto path = vocabularyFile(static_cast<int>(state.range(0)));
  std::size_t words = 0, bytes = 0;
  for (auto _ : state) {
    const Vocabulary v = Vocabulary::load(path);
    words = v.wordCount();
    bytes = v.memoryBytes();
    benchmark::DoNotOptimize(v.fingerprint());
  }
  state.counters["words"] = static_cast<double>(words);
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
}
BENCHMARK(BM_VocabularyLoad)->Arg(4)->Arg(5)->Arg(6)->Unit(benchmark::kMillisecond)->Iterations(3);

// What the huge-page allocator buys: reading the million-word file into fresh memory from
// the ordinary heap versus from 2 MiB pages (the loader's case: a fresh array per load).
template <typename Vector>
void readFileInto(benchmark::State& state) {
  const auto path = vocabularyFile(6);
  const auto size = static_cast<std::size_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    Vector bytes(size);
    std::FILE* f = std::fopen(path.c_str(), "rb");
    const std::size_t read = std::fread(bytes.data(), 1, size, f);
    std::fclose(f);
    benchmark::DoNotOptimize(read);
  }
  state.counters["MB"] = static_cast<double>(size) / 1e6;
}
void BM_ReadVocabularyFileHeap(benchmark::State& state) {
  readFileInto<std::vector<char>>(state);
}
void BM_ReadVocabularyFileHugePages(benchmark::State& state) {
  readFileInto<HugePageVector<char>>(state);
}
BENCHMARK(BM_ReadVocabularyFileHeap)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadVocabularyFileHugePages)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_TransformKeyframe(benchmark::State& state) {
  const Vocabulary v = Vocabulary::load(vocabularyFile(static_cast<int>(state.range(0))));
  std::mt19937_64 rng(2);
  const DescriptorMatrix d = randomDescriptors(static_cast<int>(state.range(1)), kDim, rng);
  BowVector bow;
  FeatureVector direct;
  for (auto _ : state) {
    v.transform(d, bow, &direct, 2);
    benchmark::DoNotOptimize(bow.data());
  }
  state.counters["words"] = static_cast<double>(v.wordCount());
  state.counters["features"] = static_cast<double>(d.rows());
}
BENCHMARK(BM_TransformKeyframe)->Args({5, 500})->Args({6, 500})->Args({6, 1000})->Unit(benchmark::kMillisecond);

// A bag of words like a keyframe's: `present` words drawn uniformly from `words`.
BowVector randomBow(std::mt19937_64& rng, std::uint32_t words, int present) {
  std::uniform_int_distribution<std::uint32_t> word(0, words - 1);
  std::map<WordId, float> entries;
  while (static_cast<int>(entries.size()) < present) entries[word(rng)] += 1.0f;
  BowVector bow;
  for (const auto& [w, c] : entries) bow.push_back({w, c / static_cast<float>(present)});
  return bow;
}

void BM_DatabaseQuery(benchmark::State& state) {
  // A million-word vocabulary, 500 words per keyframe; the query sees every keyframe but the
  // last 40 (the recency window).
  const auto keyframes = static_cast<std::size_t>(state.range(0));
  std::mt19937_64 rng(3);
  KeyframeDatabase db;
  for (std::size_t k = 0; k < keyframes; ++k) db.add(randomBow(rng, 1'000'000, 500), {});
  LoopDetector detector;
  std::vector<BowVector> queries;
  for (int i = 0; i < 64; ++i) queries.push_back(randomBow(rng, 1'000'000, 500));
  std::size_t i = 0;
  const auto before = static_cast<KeyframeIndex>(keyframes > 40 ? keyframes - 40 : 0);
  for (auto _ : state) {
    auto c = detector.detect(db, queries[i++ % queries.size()], 0.5, static_cast<KeyframeIndex>(keyframes), before);
    benchmark::DoNotOptimize(c);
  }
  state.counters["keyframes"] = static_cast<double>(keyframes);
  state.counters["db_MB"] = static_cast<double>(db.memoryBytes()) / 1e6;
  state.counters["bytes_per_kf"] = static_cast<double>(db.memoryBytes()) / static_cast<double>(keyframes);
}
BENCHMARK(BM_DatabaseQuery)->Arg(100)->Arg(1000)->Arg(10000)->Arg(30000)->Unit(benchmark::kMicrosecond);

// Two keyframes seeing the same 500 points; NN matching (direct index or brute force) + PnP.
void BM_VerifyCandidate(benchmark::State& state) {
  const bool direct_index = state.range(0) != 0;
  std::mt19937_64 rng(4);
  const int n = 500;
  const DescriptorMatrix descriptors = randomDescriptors(n, kDim, rng);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  LoopKeyframe candidate, query;
  DescriptorMatrix query_descriptors = descriptors;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Isometry3d T_cq = Eigen::Translation3d(0.3, 0.0, 0.1) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < kDim; ++j) query_descriptors(i, j) += noise(rng);
    query_descriptors.row(i).normalize();
    const Eigen::Vector3d p(4.0 * u(rng), 3.0 * u(rng), 8.0 + 2.0 * u(rng));
    candidate.points_body.push_back(p.cast<float>());
    candidate.normalized.emplace_back(p.x() / p.z(), p.y() / p.z());
    candidate.pixels.emplace_back(0.0f, 0.0f);
    const Eigen::Vector3d q = T_cq.inverse() * p;
    query.normalized.emplace_back(q.x() / q.z(), q.y() / q.z());
    query.pixels.emplace_back(0.0f, 0.0f);
    query.points_body.emplace_back(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  }
  const Vocabulary v = Vocabulary::load(vocabularyFile(5));
  BowVector bow;
  FeatureVector fq, fc;
  v.transform(query_descriptors, bow, &fq, 2);
  v.transform(descriptors, bow, &fc, 2);
  candidate.descriptors = CompactDescriptors::fromFloat(descriptors, DescriptorStorage::kInt8);
  query.descriptors = CompactDescriptors::fromFloat(query_descriptors, DescriptorStorage::kInt8);
  NearestNeighbourMatcherConfig mc;
  mc.use_direct_index = direct_index;
  mc.only_candidate_points = false;  // the two matchers as before issue 20 (their figures in docs)
  NearestNeighbourMatcher matcher(mc);
  const GeometricVerifier verifier;
  std::vector<KeyframeMatch> matches;
  int inliers = 0;
  for (auto _ : state) {
    matcher.match(query, fq, candidate, fc, matches);
    const auto outcome =
        verifier.verify(query, candidate, matches, Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity());
    inliers = outcome.inliers;
  }
  state.counters["matches"] = static_cast<double>(matches.size());
  state.counters["inliers"] = inliers;
  // What the stage keeps per keyframe of 500 features (256-d float descriptors dominate).
  state.counters["keyframe_KB"] = static_cast<double>(candidate.memoryBytes()) / 1e3;
}
BENCHMARK(BM_VerifyCandidate)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_PoseGraphOptimize(benchmark::State& state) {
  // A drifting circle of n keyframes closed by 5 loop edges at the end.
  const auto n = static_cast<int>(state.range(0));
  PoseGraphConfig config;
  config.linear_solver = static_cast<PoseGraphConfig::LinearSolver>(state.range(1));
  std::vector<Eigen::Isometry3d> truth, vio;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / (n - 5);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(10.0 * std::cos(a), 10.0 * std::sin(a), 1.0);
    FourDofTransform d;
    d.yaw = 0.0005 * k;
    d.translation = Eigen::Vector3d(0.002, -0.001, 0.0) * k;
    truth.push_back(T);
    vio.push_back(d.apply(T));
  }
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    PoseGraph graph(config);
    for (int k = 0; k < n; ++k) graph.addNode(k, 1, vio[static_cast<std::size_t>(k)]);
    for (int j = 0; j < 5; ++j) {
      graph.addLoopEdge(static_cast<NodeIndex>(j), static_cast<NodeIndex>(n - 5 + j),
                        truth[static_cast<std::size_t>(j)].inverse() * truth[static_cast<std::size_t>(n - 5 + j)]);
    }
    state.ResumeTiming();
    iterations = graph.optimize().iterations;
  }
  state.counters["nodes"] = n;
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_PoseGraphOptimize)
    ->ArgsProduct({{100, 1000, 3000}, {1, 2}})  // solver: 1 Cholesky, 2 CG (0 auto)
    ->Unit(benchmark::kMillisecond);

// The long run's case (docs/benchmarks.md, "A 30-minute looping run"): a path that laps the
// same circle (45 keyframes a lap), a loop edge from a share of the keyframes of every lap after
// the first (second argument, percent; the long run had 39 %) into an earlier lap, already optimised; then 12 new keyframes and one new loop, and
// the whole graph re-solved. What the pose-graph thread does after each loop late in the run.
void BM_PoseGraphReoptimizeLooping(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  const double loop_share = static_cast<double>(state.range(1)) / 100.0;
  PoseGraphConfig config;
  config.linear_solver = static_cast<PoseGraphConfig::LinearSolver>(state.range(2));
  constexpr int kPerLap = 45;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Isometry3d> truth, vio;
  FourDofTransform drift;
  for (int k = 0; k < n + 12; ++k) {
    const double a = 2.0 * std::numbers::pi * k / kPerLap;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(a + 0.5 * std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(1.6 * std::cos(a), 1.6 * std::sin(a), 1.0);
    drift.yaw += 2e-4 * gauss(rng);
    drift.translation += Eigen::Vector3d(gauss(rng), gauss(rng), 0.3 * gauss(rng)) * 1e-3;
    truth.push_back(T);
    vio.push_back(drift.apply(T));
  }
  const auto loop = [&](PoseGraph& graph, int query) {
    const int laps_back = 1 + static_cast<int>(u(rng) * (query / kPerLap));
    const int candidate = query - laps_back * kPerLap;
    graph.addLoopEdge(static_cast<NodeIndex>(candidate), static_cast<NodeIndex>(query),
                      truth[static_cast<std::size_t>(candidate)].inverse() * truth[static_cast<std::size_t>(query)]);
  };
  PoseGraph base(config);
  for (int k = 0; k < n; ++k) {
    base.addNode(k, 1, vio[static_cast<std::size_t>(k)]);
    if (k >= kPerLap && u(rng) < loop_share) loop(base, k);
  }
  base.optimize();
  int iterations = 0, loops = 0;
  for (auto _ : state) {
    state.PauseTiming();
    PoseGraph graph = base;
    for (int k = n; k < n + 12; ++k) graph.addNode(k, 1, vio[static_cast<std::size_t>(k)]);
    loop(graph, n + 11);
    state.ResumeTiming();
    iterations = graph.optimize().iterations;
    loops = static_cast<int>(graph.loopEdgeCount());
  }
  state.counters["nodes"] = n + 12;
  state.counters["loops"] = loops;
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_PoseGraphReoptimizeLooping)
    ->ArgsProduct({{500, 1000, 2000, 4000}, {5, 10, 40}, {1, 2}})  // solver: 1 Cholesky, 2 CG (0 auto)
    ->Unit(benchmark::kMillisecond);

void BM_TrainVocabulary(benchmark::State& state) {
  // 100 images x 1000 descriptors (256-d), k = 10, L = 4: 100k descriptors into <= 10^4 words.
  std::mt19937_64 rng(5);
  TrainingSet set({"superpoint", kDim});
  for (int i = 0; i < 100; ++i) set.addImage(randomDescriptors(1000, kDim, rng));
  VocabularyTrainingOptions options;
  options.levels = static_cast<int>(state.range(0));
  std::size_t words = 0;
  for (auto _ : state) words = trainVocabulary(set, options).wordCount();
  state.counters["descriptors"] = static_cast<double>(set.descriptorCount());
  state.counters["words"] = static_cast<double>(words);
}
BENCHMARK(BM_TrainVocabulary)->Arg(4)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace supervins::loop
