#include "supervins/io/output_path.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

void checkOutputWritable(const std::filesystem::path& path, const std::string& option) {
  namespace fs = std::filesystem;
  const auto fail = [&](const std::string& why) {
    throw InputError(path.string(), 0, fmt::format("{} cannot be written: {}", option, why));
  };
  if (path.empty()) fail("empty path");
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail("it is a folder");
  // The nearest existing ancestor: writeFileAtomically creates the folders below it.
  fs::path folder = fs::absolute(path, ec).parent_path();
  while (!folder.empty() && !fs::exists(folder, ec)) {
    if (folder == folder.parent_path()) break;
    folder = folder.parent_path();
  }
  if (!fs::is_directory(folder, ec)) fail(fmt::format("{} is not a folder", folder.string()));
  // Root passes access(W_OK) on read-only mounts and foreign folders alike: try a real file.
  const fs::path probe = folder / fmt::format(".{}.write-check-{}", path.filename().string(), ::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) fail(fmt::format("cannot create a file in {}: {}", folder.string(), std::strerror(errno)));
  ::close(fd);
  fs::remove(probe, ec);
}

}  // namespace supervins
