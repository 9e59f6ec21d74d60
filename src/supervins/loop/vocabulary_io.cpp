// Vocabulary files. Binary: the arrays as they sit in memory, behind a small header, so that
// loading is a few large reads (bench/loop measures a million words). Text: one line per node,
// for reading and diffing; it round-trips exactly (floats are printed in their shortest exact
// form). Both carry the format version and the descriptor kind, so a vocabulary made for
// another extractor can be refused.

#include <charconv>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "supervins/common/error.h"
#include "supervins/common/text_file.h"
#include "supervins/io/atomic_file.h"
#include "supervins/loop/binary_file.h"
#include "supervins/loop/quantized_descriptor.h"
#include "supervins/loop/vocabulary.h"

namespace supervins::loop {

namespace {

constexpr std::string_view kBinaryMagic = "SVINSVOC";
constexpr std::string_view kTextMagic = "supervins-vocabulary";
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::string_view kWeighting = "tf-idf";
constexpr std::string_view kScoring = "l1";
constexpr std::size_t kMaxNameLength = 64;

// Everything after the magic except the trailing checksum.
void writeBinary(BinaryWriter& w, const VocabularyTree& t) {
  w.write(kFormatVersion);
  w.writeString(t.kind.extractor);
  w.write(static_cast<std::int32_t>(t.kind.dimension));
  w.write(static_cast<std::int32_t>(t.branching));
  w.write(static_cast<std::int32_t>(t.levels));
  w.writeString(kWeighting);
  w.writeString(kScoring);
  w.write(t.training_images);
  w.write(t.training_descriptors);
  w.write(static_cast<std::uint64_t>(t.nodeCount()));
  w.write(static_cast<std::uint64_t>(t.wordCount()));
  w.writeArray(t.first_child.data(), t.first_child.size());
  w.writeArray(t.child_count.data(), t.child_count.size());
  w.writeArray(t.word_of_node.data(), t.word_of_node.size());
  w.writeArray(t.centroid_scale.data(), t.centroid_scale.size());
  w.writeArray(t.centroid_squared_norm.data(), t.centroid_squared_norm.size());
  w.writeArray(t.centroids.data(), t.centroids.size());
  w.writeArray(t.word_weight.data(), t.word_weight.size());
  w.writeArray(t.node_of_word.data(), t.node_of_word.size());
}

void requireSupported(const std::string& path, std::string_view what, std::string_view value,
                      std::string_view expected) {
  if (value != expected) {
    throw InputError(path, 0,
                     fmt::format("vocabulary uses {} '{}'; this build supports only '{}'", what, value, expected));
  }
}

void requireVersion(const std::string& path, std::uint64_t version) {
  if (version != kFormatVersion) {
    throw InputError(path, 0,
                     fmt::format("vocabulary format version {} is not supported (this build reads version {})", version,
                                 kFormatVersion));
  }
}

void checkHeaderCounts(const std::string& path, int dimension, std::uint64_t nodes, std::uint64_t words) {
  if (dimension < 1 || dimension > 4096) {
    throw InputError(path, 0, fmt::format("garbled vocabulary: descriptor dimension {}", dimension));
  }
  if (nodes == 0 || nodes >= kNoWord || words == 0 || words > nodes) {
    throw InputError(path, 0, fmt::format("garbled vocabulary: {} nodes, {} words", nodes, words));
  }
}

// Fills `tree`; returns the verified CRC (the fingerprint).
std::uint32_t readBinary(BinaryReader& r, VocabularyTree& t) {
  requireVersion(r.path(), r.read<std::uint32_t>("format version"));
  t.kind.extractor = r.readString("extractor name", kMaxNameLength);
  t.kind.dimension = r.read<std::int32_t>("dimension");
  t.branching = r.read<std::int32_t>("branching");
  t.levels = r.read<std::int32_t>("levels");
  requireSupported(r.path(), "weighting", r.readString("weighting", kMaxNameLength), kWeighting);
  requireSupported(r.path(), "scoring", r.readString("scoring", kMaxNameLength), kScoring);
  t.training_images = r.read<std::uint64_t>("training image count");
  t.training_descriptors = r.read<std::uint64_t>("training descriptor count");
  const auto nodes = r.read<std::uint64_t>("node count");
  const auto words = r.read<std::uint64_t>("word count");
  checkHeaderCounts(r.path(), t.kind.dimension, nodes, words);
  const auto dim = static_cast<std::uint64_t>(t.kind.dimension);
  r.requireRemaining(nodes * (5 * 4 + dim) + words * 8,
                     fmt::format("{} nodes of {}-d centroids and {} words", nodes, dim, words));

  const auto readAll = [&](auto& array, std::uint64_t count, std::string_view field) {
    array.resize(count);
    r.readArray(array.data(), array.size(), field);
  };
  readAll(t.first_child, nodes, "first children");
  readAll(t.child_count, nodes, "child counts");
  readAll(t.word_of_node, nodes, "node words");
  readAll(t.centroid_scale, nodes, "centroid scales");
  readAll(t.centroid_squared_norm, nodes, "centroid norms");
  readAll(t.centroids, nodes * dim, "centroids");
  readAll(t.word_weight, words, "word weights");
  readAll(t.node_of_word, words, "word nodes");
  return r.verifyChecksumAndEnd();
}

// --- text format

template <typename T>
T parseField(const TextRowReader& reader, std::size_t column, std::string_view what) {
  const std::string_view text = reader.field(column);
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) {
    reader.fail(fmt::format("column {}: '{}' is not a valid {}", column + 1, text, what));
  }
  return value;
}

std::string_view headerValue(TextRowReader& reader, std::string_view key) {
  if (!reader.next()) reader.fail(fmt::format("truncated vocabulary: missing '{}'", key));
  reader.expectFields(2);
  if (reader.field(0) != key) reader.fail(fmt::format("expected '{}', found '{}'", key, reader.field(0)));
  return reader.field(1);
}

template <typename T>
T headerNumber(TextRowReader& reader, std::string_view key) {
  headerValue(reader, key);
  return parseField<T>(reader, 1, "number");
}

VocabularyTree readText(const std::filesystem::path& path) {
  TextRowReader reader(path);
  VocabularyTree t;
  requireVersion(reader.path(), headerNumber<std::uint64_t>(reader, kTextMagic));
  t.kind.extractor = std::string(headerValue(reader, "extractor"));
  t.kind.dimension = headerNumber<int>(reader, "dimension");
  t.branching = headerNumber<int>(reader, "branching");
  t.levels = headerNumber<int>(reader, "levels");
  requireSupported(reader.path(), "weighting", headerValue(reader, "weighting"), kWeighting);
  requireSupported(reader.path(), "scoring", headerValue(reader, "scoring"), kScoring);
  t.training_images = headerNumber<std::uint64_t>(reader, "training_images");
  t.training_descriptors = headerNumber<std::uint64_t>(reader, "training_descriptors");
  const auto nodes = headerNumber<std::uint64_t>(reader, "nodes");
  const auto words = headerNumber<std::uint64_t>(reader, "words");
  checkHeaderCounts(reader.path(), t.kind.dimension, nodes, words);
  const auto dim = static_cast<std::size_t>(t.kind.dimension);

  t.first_child.reserve(nodes);
  t.child_count.reserve(nodes);
  t.word_of_node.reserve(nodes);
  t.centroid_scale.reserve(nodes);
  t.centroid_squared_norm.reserve(nodes);
  t.centroids.reserve(nodes * dim);
  t.word_weight.assign(words, 0.0f);
  t.node_of_word.assign(words, 0);
  for (std::uint64_t i = 0; i < nodes; ++i) {
    if (!reader.next()) {
      reader.fail(fmt::format("truncated vocabulary: {} node lines announced, {} found", nodes, i));
    }
    reader.expectFields(6 + dim);
    if (parseField<std::uint64_t>(reader, 0, "node number") != i) reader.fail(fmt::format("expected node {}", i));
    t.first_child.push_back(parseField<std::uint32_t>(reader, 1, "first child"));
    t.child_count.push_back(parseField<std::uint32_t>(reader, 2, "child count"));
    if (reader.field(3) == "-") {
      t.word_of_node.push_back(kNoWord);
    } else {
      const auto word = parseField<std::uint32_t>(reader, 3, "word");
      if (word >= words) reader.fail(fmt::format("word {} out of range ({} words)", word, words));
      t.word_of_node.push_back(word);
      t.node_of_word[word] = static_cast<std::uint32_t>(i);
      t.word_weight[word] = parseField<float>(reader, 4, "weight");
    }
    const float scale = parseField<float>(reader, 5, "scale");
    t.centroid_scale.push_back(scale);
    const std::size_t first = t.centroids.size();
    for (std::size_t d = 0; d < dim; ++d) {
      const int v = parseField<int>(reader, 6 + d, "integer");
      if (v < -127 || v > 127) reader.fail(fmt::format("column {}: {} outside -127..127", 7 + d, v));
      t.centroids.push_back(static_cast<std::int8_t>(v));
    }
    t.centroid_squared_norm.push_back(quantizedSquaredNorm(t.centroids.data() + first, scale, t.kind.dimension));
  }
  if (reader.next()) reader.fail("unexpected line after the last node");
  return t;
}

}  // namespace

std::uint32_t vocabularyFingerprint(const VocabularyTree& tree) {
  // The CRC the binary file stores, computed by serialising to a stream that keeps nothing.
  std::ostream discard(nullptr);
  BinaryWriter writer(discard);
  writeBinary(writer, tree);
  return writer.checksum();
}

Vocabulary Vocabulary::load(const std::filesystem::path& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    std::string start(kTextMagic.size(), '\0');
    probe.read(start.data(), static_cast<std::streamsize>(start.size()));
    if (probe && start == kTextMagic) return Vocabulary(readText(path), path.string());
  }
  BinaryReader reader(path, "vocabulary");
  if (!reader.readMagic(kBinaryMagic)) {
    throw InputError(path.string(), 0, "not a SuperVINS vocabulary (neither the binary nor the text format)");
  }
  VocabularyTree tree;
  const std::uint32_t crc = readBinary(reader, tree);
  return Vocabulary(std::move(tree), path.string(), crc);
}

void Vocabulary::save(const std::filesystem::path& path) const {
  writeFileAtomically(path, [&](std::ostream& out) {
    BinaryWriter writer(out);
    writer.writeMagic(kBinaryMagic);
    writeBinary(writer, tree_);
    writer.writeChecksum();
  });
}

void Vocabulary::saveText(const std::filesystem::path& path) const {
  const auto& t = tree_;
  writeFileAtomically(path, [&](std::ostream& out) {
    out << kTextMagic << ' ' << kFormatVersion << '\n';
    out << "extractor " << t.kind.extractor << '\n';
    out << "dimension " << t.kind.dimension << '\n';
    out << "branching " << t.branching << '\n';
    out << "levels " << t.levels << '\n';
    out << "weighting " << kWeighting << '\n';
    out << "scoring " << kScoring << '\n';
    out << "training_images " << t.training_images << '\n';
    out << "training_descriptors " << t.training_descriptors << '\n';
    out << "nodes " << t.nodeCount() << '\n';
    out << "words " << t.wordCount() << '\n';
    out << "# One line per node, breadth-first from the root (node 0):\n"
           "# node first_child child_count word weight scale q[0] .. q[dimension-1]\n"
           "# The centroid is scale * q; word and weight are '-' for an inner node.\n";
    const auto dim = static_cast<std::size_t>(t.kind.dimension);
    fmt::memory_buffer line;
    for (std::size_t i = 0; i < t.nodeCount(); ++i) {
      line.clear();
      auto it = std::back_inserter(line);
      it = fmt::format_to(it, "{} {} {} ", i, t.first_child[i], t.child_count[i]);
      const std::uint32_t word = t.word_of_node[i];
      if (word == kNoWord) {
        it = fmt::format_to(it, "- - ");
      } else {
        it = fmt::format_to(it, "{} {} ", word, t.word_weight[word]);
      }
      it = fmt::format_to(it, "{}", t.centroid_scale[i]);
      const std::int8_t* q = t.centroids.data() + i * dim;
      for (std::size_t d = 0; d < dim; ++d) it = fmt::format_to(it, " {}", static_cast<int>(q[d]));
      line.push_back('\n');
      out.write(line.data(), static_cast<std::streamsize>(line.size()));
    }
  });
}

}  // namespace supervins::loop
