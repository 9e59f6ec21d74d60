#include "supervins/io/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

namespace fs = std::filesystem;

namespace {

std::string reason(int error) {
  return std::generic_category().message(error);
}

// Whether files can be created in `folder` or, when it does not exist yet, in the nearest
// existing folder above it (writeFileAtomically creates the rest).
std::optional<std::string> folderProblem(const fs::path& folder) {
  fs::path existing = folder.empty() ? fs::path(".") : folder;
  while (true) {
    std::error_code ec;
    const fs::file_status status = fs::status(existing, ec);
    if (fs::exists(status)) {
      if (!fs::is_directory(status)) return fmt::format("{} is a file, not a folder", existing.string());
      break;
    }
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
      return fmt::format("cannot look at {}: {}", existing.string(), ec.message());
    const fs::path parent = existing.parent_path();
    if (parent.empty() || parent == existing) {
      existing = parent.empty() ? fs::path(".") : parent;
      break;
    }
    existing = parent;
  }
  // Permissions alone do not say it (root, ACLs, read-only mounts, a full disk): try it.
  std::string probe = (existing / ".supervins-write-probe-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) return fmt::format("cannot create files in folder {}: {}", existing.string(), reason(errno));
  ::close(fd);
  ::unlink(probe.c_str());
  return std::nullopt;
}

}  // namespace

std::optional<std::string> outputPathProblem(const fs::path& path) {
  if (path.empty()) return "no file name given";
  if (!path.has_filename()) return "ends in a '/': a folder, expected a file name";
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::exists(status)) {
    if (fs::is_directory(status)) return "is a folder, expected a file name";
    // Renaming over a device or a socket would replace it.
    if (!fs::is_regular_file(status)) return "exists and is not a regular file";
  }
  return folderProblem(path.parent_path());
}

std::optional<std::string> outputFolderProblem(const fs::path& folder) {
  if (folder.empty()) return "no folder given";
  std::error_code ec;
  const fs::file_status status = fs::status(folder, ec);
  if (fs::exists(status) && !fs::is_directory(status)) return "is a file, expected a folder";
  return folderProblem(folder);
}

void checkWritableOutput(const fs::path& path, const std::string& what) {
  if (const auto problem = outputPathProblem(path))
    throw InputError(fmt::format("{} {}: {}", what, path.string(), *problem));
}

void writeFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path.string(), 0, "is a folder; cannot write a file in its place");
  const auto parent = path.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec)
      throw InputError(path.string(), 0, fmt::format("cannot create folder {}: {}", parent.string(), ec.message()));
  }
  auto tmp = path;
  tmp += ".tmp";
  {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw InputError(path.string(), 0,
                       fmt::format("cannot open {} for writing: {}", tmp.string(),
                                   errno != 0 ? reason(errno) : std::string("unknown reason")));
    write(out);
    out.flush();
    if (!out) {
      const int error = errno;
      out.close();
      fs::remove(tmp, ec);
      throw InputError(path.string(), 0,
                       fmt::format("write failed: {}", error != 0 ? reason(error) : std::string("disk full?")));
    }
  }
  std::error_code rename_error;
  fs::rename(tmp, path, rename_error);
  if (rename_error) {
    // Report the rename's error: cleaning up must not overwrite it (it gave "Success").
    fs::remove(tmp, ec);
    throw InputError(path.string(), 0,
                     fmt::format("cannot move the written file into place: {}", rename_error.message()));
  }
}

}  // namespace supervins
