// `supervins vocab`: train a bag-of-words vocabulary for loop closure from the extractor's
// descriptors on your own images (`train`), look at one (`info`), or convert between the
// binary and the readable text format (`convert`).

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands/commands.h"
#include "commands/dataset_source_options.h"
#include "commands/option_checks.h"
#include "supervins/common/error.h"
#include "supervins/io/euroc_dataset.h"
#include "supervins/loop/descriptor_extractor.h"
#include "supervins/loop/vocabulary_trainer.h"

namespace supervins::app {

namespace {

struct TrainArguments {
  std::vector<std::string> datasets;
  std::vector<std::string> bags;
  std::string image0_topic;
  std::vector<std::string> image_globs;
  std::string out;
  std::string text_out;
  int branching = 10;
  int levels = 6;
  int iterations = 30;
  std::uint64_t seed = 1;
  loop::DescriptorExtractorOptions extractor;
  int every = 1;
  int max_images = 0;
};

// One image to read: a file, decoded as grey, or a dataset's frame (checked against its size).
struct ImageSource {
  std::string path;
  const DatasetSource* dataset = nullptr;
  const CameraFrameRef* frame = nullptr;
};

std::vector<ImageSource> listImages(const TrainArguments& args, std::vector<std::unique_ptr<DatasetSource>>& datasets) {
  std::vector<ImageSource> images;
  const auto add = [&](std::unique_ptr<DatasetSource> dataset) {
    datasets.push_back(std::move(dataset));
    for (const auto& frame : datasets.back()->frames())
      images.push_back({frame.left.string(), datasets.back().get(), &frame});
  };
  for (const auto& dir : args.datasets) add(std::make_unique<EurocDataset>(dir));
  for (const auto& bag : args.bags) {
    DatasetSourceArguments source;
    source.bag = bag;
    source.image0_topic = args.image0_topic;
    EurocDatasetOptions options;
    options.require_imu = false;
    options.use_cam1 = false;
    add(openDatasetSource(source, "", false, false, options, true));
  }
  for (const auto& pattern : args.image_globs) {
    std::vector<cv::String> files;
    cv::glob(pattern, files, false);
    if (files.empty()) throw InputError(fmt::format("--images '{}' matches no file", pattern));
    for (const auto& f : files) images.push_back({f, nullptr});
  }
  std::vector<ImageSource> kept;
  for (std::size_t i = 0; i < images.size(); i += static_cast<std::size_t>(args.every)) {
    kept.push_back(images[i]);
    if (args.max_images > 0 && kept.size() >= static_cast<std::size_t>(args.max_images)) break;
  }
  return kept;
}

cv::Mat readGrey(const ImageSource& source) {
  if (source.dataset != nullptr) return source.dataset->loadFrameImage(*source.frame, 0, source.dataset->cam0());
  cv::Mat image = cv::imread(source.path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw InputError(source.path, 0, "cannot read or decode the image");
  return image;
}

void train(const TrainArguments& args) {
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::vector<std::unique_ptr<DatasetSource>> datasets;
  const std::vector<ImageSource> images = listImages(args, datasets);
  if (images.empty()) throw InputError("no training images (give --dataset DIR, --bag FILE or --images GLOB)");
  auto extractor = loop::makeDescriptorExtractor(args.extractor);
  loop::TrainingSet set(extractor->kind());
  fmt::print("vocab: {} images, extractor {}, k = {}, L = {} (up to {} words)\n", images.size(),
             extractor->kind().describe(), args.branching, args.levels,
             static_cast<std::uint64_t>(std::pow(static_cast<double>(args.branching), args.levels)));
  nn::Features features;
  const std::size_t step = std::max<std::size_t>(1, images.size() / 20);
  for (std::size_t i = 0; i < images.size(); ++i) {
    extractor->extract(readGrey(images[i]), features);
    set.addImage(loop::descriptorMatrix(features));
    if ((i + 1) % step == 0 || i + 1 == images.size()) {
      fmt::print("vocab: extracted {}/{} images, {} descriptors ({:.1f} s)\n", i + 1, images.size(),
                 set.descriptorCount(), elapsed());
      std::fflush(stdout);
    }
  }
  loop::VocabularyTrainingOptions options;
  options.branching = args.branching;
  options.levels = args.levels;
  options.max_iterations = args.iterations;
  options.seed = args.seed;
  const loop::Vocabulary vocabulary = loop::trainVocabulary(set, options, [&](const loop::TrainingProgress& p) {
    fmt::print("vocab: level {}/{} done, {} nodes split, {} words so far ({:.1f} s)\n", p.level, p.levels,
               p.nodes_split, p.words, elapsed());
    std::fflush(stdout);
  });
  vocabulary.save(args.out);
  if (!args.text_out.empty()) vocabulary.saveText(args.text_out);
  fmt::print("vocab: wrote {} ({} words, {} nodes, {:.1f} MB) in {:.1f} s\n", args.out, vocabulary.wordCount(),
             vocabulary.nodeCount(), static_cast<double>(vocabulary.memoryBytes()) / 1e6, elapsed());
}

void info(const std::string& path) {
  const auto start = std::chrono::steady_clock::now();
  const loop::Vocabulary v = loop::Vocabulary::load(path);
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& t = v.tree();
  fmt::print("vocabulary  {}\n", path);
  fmt::print("descriptors {}\n", v.kind().describe());
  fmt::print("tree        k = {}, L = {}: {} nodes, {} words\n", t.branching, t.levels, v.nodeCount(), v.wordCount());
  fmt::print("weighting   tf-idf, scoring l1\n");
  fmt::print("trained on  {} images, {} descriptors\n", t.training_images, t.training_descriptors);
  fmt::print("memory      {:.1f} MB, loaded in {:.3f} s\n", static_cast<double>(v.memoryBytes()) / 1e6, load_s);
  fmt::print("fingerprint {:08x}\n", v.fingerprint());
}

void convert(const std::string& in, const std::string& out) {
  const loop::Vocabulary v = loop::Vocabulary::load(in);
  if (out.size() >= 4 && out.substr(out.size() - 4) == ".txt") {
    v.saveText(out);
  } else {
    v.save(out);
  }
  fmt::print("vocab: wrote {}\n", out);
}

}  // namespace

void registerVocabCommand(CLI::App& app) {
  auto* vocab = app.add_subcommand("vocab", "Train, inspect or convert a bag-of-words vocabulary for loop closure");
  vocab->require_subcommand(1);

  auto args = std::make_shared<TrainArguments>();
  auto* train_cmd = vocab->add_subcommand("train", "Train a vocabulary on the extractor's descriptors of your images");
  auto* dataset = train_cmd->add_option("--dataset", args->datasets, "EuRoC/ASL folder (cam0 images); repeatable");
  auto* images = train_cmd->add_option("--images", args->image_globs, "Image files, e.g. 'dir/*.png'; repeatable");
  dataset->check(CLI::ExistingDirectory);
  auto* bag = train_cmd->add_option("--bag", args->bags, "ROS 1 bag (its image0 topic's images); repeatable")
                  ->check(CLI::ExistingFile);
  train_cmd
      ->add_option("--image0-topic", args->image0_topic, "The bags' image topic (default: EuRoC's /cam0/image_raw)")
      ->needs(bag);
  (void)images;
  train_cmd->add_option("--out", args->out, "Vocabulary file to write (binary)")
      ->required()
      ->check(writableOutputFile());
  train_cmd->add_option("--text", args->text_out, "Also write the readable text format here");
  train_cmd->add_option("--k", args->branching, "Branching factor")->capture_default_str()->check(CLI::Range(2, 255));
  train_cmd->add_option("--levels", args->levels, "Depth of the tree")->capture_default_str()->check(CLI::Range(1, 16));
  train_cmd->add_option("--iterations", args->iterations, "Lloyd iterations per node at most")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  train_cmd->add_option("--seed", args->seed, "Random seed (training is deterministic for a seed)")
      ->capture_default_str();
  train_cmd->add_option("--extractor", args->extractor.name, "Descriptor extractor: superpoint, xfeat or sift")
      ->capture_default_str()
      ->check(CLI::IsMember(loop::descriptorExtractorNames()));
  train_cmd->add_option("--weights", args->extractor.weights, "Weights of a learned extractor (safetensors)")
      ->check(CLI::ExistingFile);
  train_cmd->add_option("--max-features", args->extractor.max_features, "Keypoints per image at most")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  train_cmd->add_option("--every", args->every, "Use every n-th image")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  train_cmd->add_option("--max-images", args->max_images, "Use at most this many images (0: all)")
      ->capture_default_str();
  train_cmd->callback([args] {
    if (args->datasets.empty() && args->bags.empty() && args->image_globs.empty())
      throw CLI::RequiredError("--dataset, --bag or --images");
    train(*args);
  });

  auto info_path = std::make_shared<std::string>();
  auto* info_cmd = vocab->add_subcommand("info", "Print what a vocabulary file holds");
  info_cmd->add_option("file", *info_path, "Vocabulary (binary or text)")->required();
  info_cmd->callback([info_path] { info(*info_path); });

  auto convert_in = std::make_shared<std::string>();
  auto convert_out = std::make_shared<std::string>();
  auto* convert_cmd = vocab->add_subcommand("convert", "Convert between the binary and the text format (.txt)");
  convert_cmd->add_option("in", *convert_in, "Vocabulary to read")->required();
  convert_cmd->add_option("out", *convert_out, "File to write: text when it ends in .txt, else binary")->required();
  convert_cmd->callback([convert_in, convert_out] { convert(*convert_in, *convert_out); });
}

}  // namespace supervins::app
