// Vocabulary: training puts every descriptor in its own leaf, IDF weights follow their
// definition, the bag of words and the L1 score are what DBoW defines, and the binary and text
// files round-trip bit-exactly while bad files are refused with a message that says why.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>

#include "supervins/common/error.h"
#include "supervins/loop/quantized_descriptor.h"
#include "supervins/loop/vocabulary.h"
#include "supervins/loop/vocabulary_trainer.h"
#include "support/test_support.h"
#include "synthetic_descriptors.h"

namespace supervins::loop {
namespace {

namespace fs = std::filesystem;

// A small vocabulary over `images` random images of `per_image` random 32-d descriptors.
Vocabulary smallVocabulary(int images = 20, int per_image = 50, int branching = 5, int levels = 3,
                           std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  TrainingSet set(synthetic::syntheticKind(32));
  for (int i = 0; i < images; ++i) set.addImage(synthetic::randomDescriptors(per_image, 32, rng));
  VocabularyTrainingOptions options;
  options.branching = branching;
  options.levels = levels;
  options.seed = seed;
  return trainVocabulary(set, options);
}

std::string readBytes(const fs::path& path) {
  return supervins::test::readText(path);
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// The message of the InputError that loading `path` throws (fails the test when none).
std::string loadError(const fs::path& path) {
  try {
    Vocabulary::load(path);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loading " << path << " did not throw";
  return {};
}

TEST(Vocabulary, EveryTrainingDescriptorLandsInItsOwnLeaf) {
  // 60 distinct descriptors, k = 4, L = 6: deep enough for every descriptor to end alone in a
  // leaf (a node with <= k descriptors gets one child each).
  std::mt19937_64 rng(21);
  const DescriptorMatrix descriptors = synthetic::randomDescriptors(60, 32, rng);
  TrainingSet set(synthetic::syntheticKind(32));
  for (int i = 0; i < 60; i += 6) set.addImage(descriptors.middleRows(i, 6));
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 6;
  const Vocabulary vocabulary = trainVocabulary(set, options);
  EXPECT_EQ(vocabulary.wordCount(), 60u);
  std::set<WordId> words;
  const auto& tree = vocabulary.tree();
  for (int i = 0; i < 60; ++i) {
    const WordId w = vocabulary.word(descriptors.row(i).data());
    words.insert(w);
    // The leaf's centroid is the descriptor itself, up to int8 rounding (half a step).
    const NodeId leaf = tree.node_of_word[w];
    const float scale = tree.centroid_scale[leaf];
    for (int d = 0; d < 32; ++d) {
      const float centroid = scale * static_cast<float>(tree.centroids[leaf * 32 + static_cast<std::size_t>(d)]);
      EXPECT_NEAR(centroid, descriptors(i, d), 0.5f * scale + 1e-6f) << "descriptor " << i << " component " << d;
    }
  }
  EXPECT_EQ(words.size(), 60u) << "two training descriptors share a leaf";
}

TEST(Vocabulary, NoisyCopiesMostlyStayInTheirWord) {
  // A second view of a point (noise 0.02 per component, i.e. ~0.11 in distance against ~1.4
  // between random descriptors) must usually give the same word, or loop detection cannot
  // work; with 100 leaves for 400 well-spread descriptors we require 90 %.
  std::mt19937_64 rng(4);
  const DescriptorMatrix descriptors = synthetic::randomDescriptors(400, 32, rng);
  TrainingSet set(synthetic::syntheticKind(32));
  for (int i = 0; i < 400; i += 20) set.addImage(descriptors.middleRows(i, 20));
  VocabularyTrainingOptions options;
  options.branching = 10;
  options.levels = 2;
  const Vocabulary vocabulary = trainVocabulary(set, options);
  const DescriptorMatrix noisy = synthetic::perturbed(descriptors, 0.02f, rng);
  int same = 0;
  for (int i = 0; i < 400; ++i)
    same += vocabulary.word(descriptors.row(i).data()) == vocabulary.word(noisy.row(i).data());
  EXPECT_GE(same, 360);
}

TEST(Vocabulary, IdfWeightsFollowTheirDefinition) {
  // Every image holds one shared descriptor A and one of its own, B_i: A's word occurs in all N
  // images (idf log(N/N) = 0), each B_i's in one (idf log N).
  std::mt19937_64 rng(8);
  const int n = 12;
  const DescriptorMatrix shared = synthetic::randomDescriptors(1, 16, rng);
  const DescriptorMatrix own = synthetic::randomDescriptors(n, 16, rng);
  TrainingSet set(synthetic::syntheticKind(16));
  for (int i = 0; i < n; ++i) {
    DescriptorMatrix image(2, 16);
    image.row(0) = shared.row(0);
    image.row(1) = own.row(i);
    set.addImage(image);
  }
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 5;
  const Vocabulary vocabulary = trainVocabulary(set, options);
  ASSERT_EQ(vocabulary.wordCount(), static_cast<std::size_t>(n + 1));
  EXPECT_FLOAT_EQ(vocabulary.wordWeight(vocabulary.word(shared.row(0).data())), 0.0f);
  for (int i = 0; i < n; ++i) {
    EXPECT_FLOAT_EQ(vocabulary.wordWeight(vocabulary.word(own.row(i).data())), static_cast<float>(std::log(n)));
  }
  EXPECT_EQ(vocabulary.tree().training_images, static_cast<std::uint64_t>(n));
  EXPECT_EQ(vocabulary.tree().training_descriptors, static_cast<std::uint64_t>(2 * n));
}

TEST(Vocabulary, BagOfWordsIsNormalisedTfIdf) {
  const Vocabulary vocabulary = smallVocabulary();
  std::mt19937_64 rng(99);
  DescriptorMatrix descriptors = synthetic::randomDescriptors(40, 32, rng);
  descriptors.middleRows(20, 10) = descriptors.topRows(10);  // repeated words
  BowVector bow;
  FeatureVector direct;
  vocabulary.transform(descriptors, bow, &direct, 2);

  // Independent expectation: count words with word(), weight by IDF, normalise.
  std::map<WordId, double> expected;
  double total = 0.0;
  for (int i = 0; i < descriptors.rows(); ++i) {
    const WordId w = vocabulary.word(descriptors.row(i).data());
    expected[w] += vocabulary.wordWeight(w);
    total += vocabulary.wordWeight(w);
  }
  std::erase_if(expected, [](const auto& e) { return e.second <= 0.0; });
  ASSERT_EQ(bow.size(), expected.size());
  double sum = 0.0;
  auto it = expected.begin();
  for (std::size_t i = 0; i < bow.size(); ++i, ++it) {
    EXPECT_EQ(bow[i].word, it->first);
    EXPECT_NEAR(bow[i].weight, it->second / total, 1e-6);
    if (i > 0) {
      EXPECT_LT(bow[i - 1].word, bow[i].word);
    }
    sum += bow[i].weight;
  }
  EXPECT_NEAR(sum, 1.0, 1e-6);

  // Direct index: every feature once, under the node it passes at depth 2.
  ASSERT_EQ(direct.features.size(), static_cast<std::size_t>(descriptors.rows()));
  std::set<std::uint32_t> seen;
  for (std::size_t g = 0; g < direct.nodeCount(); ++g) {
    for (std::uint32_t j = direct.begin[g]; j < direct.begin[g + 1]; ++j) {
      const std::uint32_t f = direct.features[j];
      seen.insert(f);
      NodeId node = 0;
      vocabulary.word(descriptors.row(f).data(), 2, &node);
      EXPECT_EQ(node, direct.nodes[g]);
    }
  }
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(descriptors.rows()));
}

TEST(Vocabulary, L1ScoreIsDbowsDefinition) {
  const BowVector a = {{1, 0.5f}, {3, 0.25f}, {7, 0.25f}};
  const BowVector b = {{1, 0.25f}, {4, 0.5f}, {7, 0.25f}};
  // 1 - |a - b|_1 / 2 = 1 - (0.25 + 0.25 + 0.5 + 0) / 2 = 0.5.
  EXPECT_NEAR(l1Score(a, b), 0.5, 1e-12);
  EXPECT_NEAR(l1Score(a, a), 1.0, 1e-12);
  EXPECT_NEAR(l1Score(a, {{2, 1.0f}}), 0.0, 1e-12);
  EXPECT_NEAR(l1Score(a, {}), 0.0, 1e-12);
}

TEST(Vocabulary, TrainingIsDeterministicWhateverTheThreads) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const Vocabulary one = smallVocabulary(30, 60, 6, 3, 5);
  cv::setNumThreads(threads);
  const Vocabulary two = smallVocabulary(30, 60, 6, 3, 5);
  EXPECT_TRUE(one.tree() == two.tree());
  EXPECT_EQ(one.fingerprint(), two.fingerprint());
  const Vocabulary other_seed = smallVocabulary(30, 60, 6, 3, 6);
  EXPECT_NE(one.fingerprint(), other_seed.fingerprint());
}

TEST(Vocabulary, BinaryFileRoundTripsBitExactly) {
  const auto dir = supervins::test::scratchDir("voc");
  const Vocabulary vocabulary = smallVocabulary();
  vocabulary.save(dir / "a.bin");
  const Vocabulary loaded = Vocabulary::load(dir / "a.bin");
  EXPECT_TRUE(loaded.tree() == vocabulary.tree());
  EXPECT_EQ(loaded.fingerprint(), vocabulary.fingerprint());
  EXPECT_EQ(loaded.kind(), vocabulary.kind());
  loaded.save(dir / "b.bin");
  EXPECT_EQ(readBytes(dir / "a.bin"), readBytes(dir / "b.bin"));
}

TEST(Vocabulary, TextFileRoundTripsExactlyAndIsReadable) {
  const auto dir = supervins::test::scratchDir("voc");
  const Vocabulary vocabulary = smallVocabulary();
  vocabulary.saveText(dir / "v.txt");
  const std::string text = supervins::test::readText(dir / "v.txt");
  EXPECT_EQ(text.rfind("supervins-vocabulary 1\nextractor synthetic\ndimension 32\nbranching 5\nlevels 3\n", 0), 0u);
  // One line per node after the header.
  EXPECT_NE(text.find("\nnodes " + std::to_string(vocabulary.nodeCount()) + "\n"), std::string::npos);
  const Vocabulary loaded = Vocabulary::load(dir / "v.txt");
  EXPECT_TRUE(loaded.tree() == vocabulary.tree());
  vocabulary.save(dir / "a.bin");
  loaded.save(dir / "b.bin");
  EXPECT_EQ(readBytes(dir / "a.bin"), readBytes(dir / "b.bin"));
}

TEST(Vocabulary, TruncatedBinaryFilesAreRefused) {
  const auto dir = supervins::test::scratchDir("voc");
  smallVocabulary().save(dir / "good.bin");
  const std::string bytes = readBytes(dir / "good.bin");
  // Inside the magic, inside the header, inside the arrays, just before the checksum.
  for (const std::size_t keep : {std::size_t{4}, std::size_t{30}, bytes.size() / 2, bytes.size() - 1}) {
    writeBytes(dir / "cut.bin", bytes.substr(0, keep));
    const std::string message = loadError(dir / "cut.bin");
    if (keep < 8) {
      EXPECT_NE(message.find("not a SuperVINS vocabulary"), std::string::npos) << message;
    } else {
      EXPECT_NE(message.find("truncated"), std::string::npos) << keep << ": " << message;
    }
    EXPECT_NE(message.find("cut.bin"), std::string::npos) << message;
  }
  writeBytes(dir / "empty.bin", "");
  EXPECT_NE(loadError(dir / "empty.bin").find("not a SuperVINS vocabulary"), std::string::npos);
  EXPECT_NE(loadError(dir / "absent.bin").find("no such vocabulary file"), std::string::npos);
}

TEST(Vocabulary, GarbledBinaryFilesAreRefused) {
  const auto dir = supervins::test::scratchDir("voc");
  smallVocabulary().save(dir / "good.bin");
  const std::string bytes = readBytes(dir / "good.bin");

  std::string flipped = bytes;
  flipped[bytes.size() - 100] = static_cast<char>(flipped[bytes.size() - 100] ^ 0x10);
  writeBytes(dir / "flipped.bin", flipped);
  EXPECT_NE(loadError(dir / "flipped.bin").find("corrupted vocabulary file: checksum"), std::string::npos);

  std::string version = bytes;
  version[8] = 99;  // the format version follows the 8-byte magic
  writeBytes(dir / "version.bin", version);
  EXPECT_NE(loadError(dir / "version.bin").find("format version 99 is not supported"), std::string::npos);

  writeBytes(dir / "longer.bin", bytes + "xx");
  EXPECT_NE(loadError(dir / "longer.bin").find("unexpected bytes"), std::string::npos);

  writeBytes(dir / "other.bin", "this is not a vocabulary at all");
  EXPECT_NE(loadError(dir / "other.bin").find("not a SuperVINS vocabulary"), std::string::npos);
}

TEST(Vocabulary, BadTextFilesNameTheLine) {
  const auto dir = supervins::test::scratchDir("voc");
  smallVocabulary().saveText(dir / "good.txt");
  std::string text = supervins::test::readText(dir / "good.txt");
  // Corrupt the first centroid value of node 1 (line 16: 11 header lines + 3 comments + node 0).
  std::size_t line_start = 0;
  for (int line = 1; line < 16; ++line) line_start = text.find('\n', line_start) + 1;
  const std::size_t line_end = text.find('\n', line_start);
  std::string line = text.substr(line_start, line_end - line_start);
  line.replace(line.rfind(' ') + 1, std::string::npos, "400");
  supervins::test::writeText(dir / "range.txt", text.substr(0, line_start) + line + text.substr(line_end));
  const std::string message = loadError(dir / "range.txt");
  EXPECT_NE(message.find("range.txt:16:"), std::string::npos) << message;
  EXPECT_NE(message.find("outside -127..127"), std::string::npos) << message;

  supervins::test::writeText(dir / "short.txt", text.substr(0, line_end + 1));
  EXPECT_NE(loadError(dir / "short.txt").find("truncated vocabulary"), std::string::npos);
}

TEST(Vocabulary, RefusesDescriptorsOfAnotherExtractor) {
  const Vocabulary vocabulary = smallVocabulary();
  EXPECT_NO_THROW(vocabulary.requireKind(synthetic::syntheticKind(32)));
  try {
    vocabulary.requireKind({"superpoint", 256});
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("made for synthetic (32-d)"), std::string::npos) << message;
    EXPECT_NE(message.find("superpoint (256-d)"), std::string::npos) << message;
  }
  EXPECT_THROW(vocabulary.requireKind({"synthetic", 64}), InputError);
  BowVector bow;
  std::mt19937_64 rng(1);
  EXPECT_THROW(vocabulary.transform(synthetic::randomDescriptors(3, 64, rng), bow), InputError);
  DescriptorMatrix nan = synthetic::randomDescriptors(3, 32, rng);
  nan(1, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(vocabulary.transform(nan, bow), InputError);
}

struct QuantizedCentroids {
  std::vector<std::int8_t> q;
  std::vector<float> scales;
  std::vector<float> norms;
};

QuantizedCentroids quantizeAll(const DescriptorMatrix& centroids) {
  const auto dim = static_cast<int>(centroids.cols());
  QuantizedCentroids out;
  out.q.resize(static_cast<std::size_t>(centroids.size()));
  for (int c = 0; c < centroids.rows(); ++c) {
    out.scales.push_back(quantizeDescriptor(centroids.row(c).data(), dim, out.q.data() + c * dim));
    out.norms.push_back(quantizedSquaredNorm(out.q.data() + c * dim, out.scales.back(), dim));
  }
  return out;
}

TEST(QuantizedDescriptor, NearestCentroidIsWithinTheRoundingBoundOfTheExactOne) {
  // Random queries against random centroids: many near-ties, so int8 and float may disagree,
  // but only where the exact squared distances differ by less than the worst-case effect of
  // rounding. With rounding steps h_x, h_c (half the scales), the estimated squared distance
  // is off by at most E(c) = 2 (h_x |c|_1 + h_c |x|_1 + D h_x h_c) + 2 h_c |c|_1 + D h_c^2.
  std::mt19937_64 rng(17);
  const int dim = 64;
  const DescriptorMatrix centroids = synthetic::randomDescriptors(10, dim, rng);
  const DescriptorMatrix queries = synthetic::randomDescriptors(2000, dim, rng);
  const QuantizedCentroids qc = quantizeAll(centroids);
  std::vector<std::int8_t> qx(dim);
  int disagreements = 0;
  for (int i = 0; i < queries.rows(); ++i) {
    const float sx = quantizeDescriptor(queries.row(i).data(), dim, qx.data());
    const int fast = nearestQuantizedCentroid(qx.data(), sx, qc.q.data(), qc.scales.data(), qc.norms.data(), 10, dim);
    const Eigen::VectorXd d2 = (centroids.rowwise() - queries.row(i)).rowwise().squaredNorm().cast<double>();
    Eigen::Index exact = 0;
    d2.minCoeff(&exact);
    if (fast == static_cast<int>(exact)) continue;
    ++disagreements;
    const auto bound = [&](int c) {
      const double hx = 0.5 * sx;
      const double hc = 0.5 * qc.scales[static_cast<std::size_t>(c)];
      const double c1 = centroids.row(c).cwiseAbs().sum();
      const double x1 = queries.row(i).cwiseAbs().sum();
      return 2.0 * (hx * c1 + hc * x1 + dim * hx * hc) + 2.0 * hc * c1 + dim * hc * hc;
    };
    EXPECT_LE(d2(fast) - d2(exact), bound(fast) + bound(static_cast<int>(exact))) << "query " << i;
  }
  // Not a requirement, a sanity check that near-ties are what this test exercises.
  EXPECT_LT(disagreements, 100);
}

TEST(QuantizedDescriptor, SecondViewsOfCentroidsAlwaysFindTheirCentroid) {
  // The situation in a vocabulary tree: a descriptor near one child (noise 0.02 per component,
  // ~0.16 away) and ~1.4 from the others. Rounding (< 0.01 in distance) cannot flip that.
  std::mt19937_64 rng(23);
  const int dim = 256;
  const DescriptorMatrix centroids = synthetic::randomDescriptors(10, dim, rng);
  const QuantizedCentroids qc = quantizeAll(centroids);
  std::vector<std::int8_t> qx(dim);
  for (int c = 0; c < 10; ++c) {
    const DescriptorMatrix views = synthetic::perturbed(centroids.row(c).replicate(50, 1), 0.02f, rng);
    for (int i = 0; i < views.rows(); ++i) {
      const float sx = quantizeDescriptor(views.row(i).data(), dim, qx.data());
      EXPECT_EQ(nearestQuantizedCentroid(qx.data(), sx, qc.q.data(), qc.scales.data(), qc.norms.data(), 10, dim), c);
    }
  }
}

}  // namespace
}  // namespace supervins::loop
