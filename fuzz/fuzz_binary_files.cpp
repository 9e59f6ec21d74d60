// Binary inputs: safetensors weights, bag-of-words vocabularies (binary and text) and
// loop-closure map files.
#include "fuzz_support.h"
#include "supervins/loop/map_file.h"
#include "supervins/loop/vocabulary.h"
#include "supervins/nn/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace supervins;
  if (size < 1) return 0;
  const int which = data[0] % 4;
  const char* names[] = {"w.safetensors", "v.bin", "v.txt", "m.map"};
  const auto path = fuzz::writeInput(data + 1, size - 1, names[which]);
  SUPERVINS_FUZZ_EXPECTED_ERRORS({
    switch (which) {
      case 0: {
        const auto f = nn::SafetensorsFile::open(path);
        for (const std::string& name : f.names()) {
          if (f.entry(name).dtype == nn::DType::kF32) (void)f.floats(name);
        }
        break;
      }
      case 1:
      case 2: loop::Vocabulary::load(path); break;
      default: loop::readMap(path); break;
    }
  });
}
