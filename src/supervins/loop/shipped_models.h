#pragma once
// Where the files shipped in the repository's models/ folder are: the default vocabulary and the
// SuperPoint weights whose descriptors it was trained on (scripts/train_vocabulary.sh). The
// folder is fixed at configure time (the source tree), as the simulator's default data folder.

#include <filesystem>

namespace supervins::loop {

/// models/vocabulary_superpoint_supervins.bin
std::filesystem::path shippedVocabularyPath();
/// models/superpoint_supervins.safetensors
std::filesystem::path shippedSuperPointWeightsPath();
/// models/lightglue_supervins.safetensors (the matcher trained with those SuperPoint weights)
std::filesystem::path shippedLightGlueWeightsPath();

}  // namespace supervins::loop
