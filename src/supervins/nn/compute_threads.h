#pragma once
// How many threads one network call may use. oneDNN (Debian's build) parallelises each primitive
// with OpenMP, and every primitive execution ends in a barrier. On the 2-core target, with an
// estimator thread beside the front end (or other processes on a shared machine), a barrier
// waits for a thread that the scheduler has descheduled: on the 2-core dev machine under load,
// the official 9-layer LightGlue at 256 + 256 points took 2113-12808 ms with 2 OpenMP threads and
// 302-347 ms with 1 (docs/benchmarks.md, "Threads"). So the networks default to 1 thread, and a
// caller that owns an idle machine can ask for more.
//
// The limit is OpenMP's per-thread "nthreads" setting, so it applies to the calling thread only
// (other threads of the process keep theirs) and is restored on scope exit. Primitives must be
// created and executed under the same limit: oneDNN sizes a primitive's work split when it is
// created, which is why every public entry that creates or runs primitives (detectAndDescribe,
// match) opens one.

namespace supervins::nn {

class ComputeThreads {
 public:
  /// `threads` <= 0 leaves the library's default (all cores).
  explicit ComputeThreads(int threads);
  ~ComputeThreads();
  ComputeThreads(const ComputeThreads&) = delete;
  ComputeThreads& operator=(const ComputeThreads&) = delete;

 private:
  int previous_ = 0;
  bool changed_ = false;
};

}  // namespace supervins::nn
