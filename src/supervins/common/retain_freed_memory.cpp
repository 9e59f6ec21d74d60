#include "supervins/common/retain_freed_memory.h"

#include <malloc.h>

namespace supervins {

bool retainFreedMemory() {
  // 1 GiB: larger than any steady-state heap of the pipeline, so the heap top is never trimmed.
  constexpr int kTrimThreshold = 1 << 30;
  // 32 MiB is glibc's largest mmap threshold on 64-bit; every per-frame buffer (a 752x480
  // float image is 1.4 MB) then comes from the heap. Setting it also fixes the threshold, which
  // glibc otherwise adjusts as blocks are freed.
  constexpr int kMmapThreshold = 32 << 20;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1;
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1;
  return trim_ok && mmap_ok;
}

bool cLibraryAllocator() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return false;
#else
  return true;
#endif
#else
  return true;
#endif
}

}  // namespace supervins
