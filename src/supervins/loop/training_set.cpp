#include "supervins/loop/training_set.h"

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins::loop {

void TrainingSet::addImage(const DescriptorMatrix& descriptors) {
  if (kind_.dimension < 1)
    throw InputError(fmt::format("training set for {}: dimension must be >= 1", kind_.describe()));
  if (descriptors.rows() > 0 && descriptors.cols() != kind_.dimension) {
    throw InputError(fmt::format("image {} has {}-d descriptors, the training set holds {}", image_begin_.size(),
                                 descriptors.cols(), kind_.describe()));
  }
  if (!descriptors.allFinite())
    throw InputError(fmt::format("image {} has non-finite descriptor values", image_begin_.size()));
  image_begin_.push_back(descriptorCount());
  values_.insert(values_.end(), descriptors.data(), descriptors.data() + descriptors.size());
}

Eigen::Map<const DescriptorMatrix> TrainingSet::descriptors() const {
  return {values_.data(), static_cast<Eigen::Index>(descriptorCount()), kind_.dimension};
}

}  // namespace supervins::loop
