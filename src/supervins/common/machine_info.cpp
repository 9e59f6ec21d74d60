#include "supervins/common/machine_info.h"

#include <sys/utsname.h>

#include <fstream>
#include <sstream>
#include <thread>

namespace supervins {

namespace {

// The value of the first "key : value" line of a /proc file whose key is `key`.
std::string procField(const char* file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string name = line.substr(0, colon);
    while (!name.empty() && (name.back() == ' ' || name.back() == '\t')) name.pop_back();
    if (name != key) continue;
    std::string value = line.substr(colon + 1);
    const auto first = value.find_first_not_of(" \t");
    return first == std::string::npos ? "" : value.substr(first);
  }
  return "";
}

}  // namespace

MachineInfo machineInfo() {
  MachineInfo info;
  info.cpu_model = procField("/proc/cpuinfo", "model name");
  if (info.cpu_model.empty()) info.cpu_model = "unknown";
  info.logical_cores = std::thread::hardware_concurrency();
  // "MemTotal:       131891256 kB"
  std::istringstream mem(procField("/proc/meminfo", "MemTotal"));
  double kib = 0.0;
  if (mem >> kib) info.memory_gib = kib / (1024.0 * 1024.0);
  utsname u{};
  if (uname(&u) == 0) {
    info.system = u.sysname;
    info.system.append(" ").append(u.release).append(" ").append(u.machine);
  }
  std::istringstream flags(procField("/proc/cpuinfo", "flags"));
  std::string flag;
  while (flags >> flag) {
    if (flag == "avx2" || flag == "fma" || flag == "avx512f" || flag == "avx512_bf16" || flag == "amx_bf16") {
      if (!info.cpu_flags.empty()) info.cpu_flags.push_back(' ');
      info.cpu_flags.append(flag);
    }
  }
  return info;
}

}  // namespace supervins
