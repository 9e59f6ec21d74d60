#pragma once
// Which extractor made a set of descriptors, and how long each one is. Vocabularies and maps
// record it, so that a file made for one extractor is refused when another one is in use:
// descriptors of different networks live in unrelated spaces even when their lengths agree.

#include <string>

#include <Eigen/Core>

namespace supervins::loop {

/// One descriptor per row (row-major, so that a descriptor is contiguous in memory).
using DescriptorMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct DescriptorKind {
  /// Extractor name as the command line spells it: "superpoint", "xfeat", "sift", "synthetic".
  std::string extractor;
  /// Floats per descriptor.
  int dimension = 0;

  bool operator==(const DescriptorKind&) const = default;
  /// "superpoint (256-d)".
  std::string describe() const { return extractor + " (" + std::to_string(dimension) + "-d)"; }
};

}  // namespace supervins::loop
