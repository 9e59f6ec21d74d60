#include "supervins/common/retain_freed_memory.h"

#include <sys/resource.h>

#include <cstring>
#include <vector>

#include <gtest/gtest.h>

namespace supervins {
namespace {

long minorPageFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// One "frame" of temporaries: 64 blocks of 64 KiB (below glibc's mmap threshold, so they come
// from the heap), written, then all freed. With glibc's defaults the 4 MiB of free heap top is
// trimmed back to the kernel after every frame (its trim threshold is 128 KiB while no mmapped
// block has been freed), so every frame faults its ~1024 pages in again.
void oneFrameOfTemporaries() {
  std::vector<char*> blocks;
  blocks.reserve(64);
  for (int i = 0; i < 64; ++i) {
    char* p = new char[64 * 1024];
    std::memset(p, i, 64 * 1024);
    blocks.push_back(p);
  }
  for (char* p : blocks) delete[] p;
}

TEST(RetainFreedMemory, SteadyStateFramesTouchNoFreshPages) {
  // AddressSanitizer replaces glibc's malloc (mallopt is not its, and freed blocks wait in its
  // quarantine instead of being reused): what this measures does not exist in such a build.
  if (!cLibraryAllocator()) GTEST_SKIP() << "built with AddressSanitizer: glibc's malloc tuning does not apply";
  ASSERT_TRUE(retainFreedMemory());
  oneFrameOfTemporaries();  // the first frame maps its pages
  const long before = minorPageFaults();
  for (int frame = 0; frame < 8; ++frame) oneFrameOfTemporaries();
  const long per_frame = (minorPageFaults() - before) / 8;
  // 1024 pages are written per frame; allow a few for the test's own bookkeeping.
  EXPECT_LT(per_frame, 8) << "freed memory went back to the kernel";
}

}  // namespace
}  // namespace supervins
