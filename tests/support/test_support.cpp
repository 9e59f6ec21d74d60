#include "support/test_support.h"

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace supervins::test {

namespace fs = std::filesystem;

std::optional<fs::path> sharedDir() {
  const char* env = std::getenv("SUPERVINS_SHARED");
  const fs::path dir = env != nullptr ? fs::path(env) : fs::path(SUPERVINS_SHARED_DIR);
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return fs::canonical(dir, ec);
  return std::nullopt;
}

std::optional<fs::path> sharedPath(const std::string& relative) {
  const auto dir = sharedDir();
  if (!dir) return std::nullopt;
  std::error_code ec;
  const fs::path path = *dir / relative;
  if (fs::exists(path, ec)) return path;
  return std::nullopt;
}

fs::path sourceDir() {
  return SUPERVINS_SOURCE_DIR;
}
fs::path binaryDir() {
  return SUPERVINS_BINARY_DIR;
}
fs::path supervinsBinary() {
  return binaryDir() / "bin" / "supervins";
}

fs::path scratchDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "global";
  const fs::path dir = binaryDir() / "test_scratch" / test / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void writeText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

CommandResult runCommand(const std::string& command_line) {
  CommandResult result;
  const std::string full = command_line + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace supervins::test
