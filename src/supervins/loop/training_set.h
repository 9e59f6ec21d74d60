#pragma once
// The descriptors a vocabulary is trained on, image by image: the image boundaries are what
// the IDF weights count (in how many images a word occurs).

#include <cstddef>
#include <span>
#include <vector>

#include "supervins/loop/descriptor_kind.h"

namespace supervins::loop {

class TrainingSet {
 public:
  explicit TrainingSet(DescriptorKind kind) : kind_(std::move(kind)) {}

  /// Appends one image's descriptors (rows). Throws InputError when their length is not the
  /// kind's dimension or a value is not finite. An image without descriptors still counts.
  void addImage(const DescriptorMatrix& descriptors);

  const DescriptorKind& kind() const { return kind_; }
  std::size_t imageCount() const { return image_begin_.size(); }
  std::size_t descriptorCount() const { return values_.size() / static_cast<std::size_t>(kind_.dimension); }
  /// All descriptors, one per row, image after image.
  Eigen::Map<const DescriptorMatrix> descriptors() const;
  /// First row of each image.
  std::span<const std::size_t> imageBegin() const { return image_begin_; }

 private:
  DescriptorKind kind_;
  std::vector<float> values_;
  std::vector<std::size_t> image_begin_;
};

}  // namespace supervins::loop
