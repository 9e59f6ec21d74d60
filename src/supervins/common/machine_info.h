#pragma once
// The machine a run ran on, for reports: timings mean little without the CPU and its core count.

#include <string>

namespace supervins {

struct MachineInfo {
  std::string cpu_model;       ///< /proc/cpuinfo "model name"; "unknown" when it is not there
  unsigned logical_cores = 0;  ///< std::thread::hardware_concurrency (0: unknown)
  double memory_gib = 0.0;     ///< /proc/meminfo MemTotal (0: unknown)
  std::string system;          ///< uname: "Linux 6.1.0-18-amd64 x86_64"
  /// CPU features that change the numbers here (avx2, avx512f, avx512_bf16), as present.
  std::string cpu_flags;
};

MachineInfo machineInfo();

}  // namespace supervins
