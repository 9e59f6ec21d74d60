#include "supervins/loop/shipped_models.h"

namespace supervins::loop {

std::filesystem::path shippedVocabularyPath() {
  return std::filesystem::path(SUPERVINS_MODELS_DIR) / "vocabulary_superpoint_supervins.bin";
}

std::filesystem::path shippedSuperPointWeightsPath() {
  return std::filesystem::path(SUPERVINS_MODELS_DIR) / "superpoint_supervins.safetensors";
}

std::filesystem::path shippedLightGlueWeightsPath() {
  return std::filesystem::path(SUPERVINS_MODELS_DIR) / "lightglue_supervins.safetensors";
}

}  // namespace supervins::loop
