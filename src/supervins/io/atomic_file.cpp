#include "supervins/io/atomic_file.h"

#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

void writeFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  std::error_code ec;
  const auto parent = path.parent_path();
  if (!parent.empty()) {
    std::filesystem::create_directories(parent, ec);
    if (ec)
      throw InputError(path.string(), 0, fmt::format("cannot create folder {}: {}", parent.string(), ec.message()));
  }
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string(), 0, "cannot open for writing");
    write(out);
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(tmp, ec);
      throw InputError(path.string(), 0, "write failed (disk full?)");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(path.string(), 0, fmt::format("cannot move the written file into place: {}", ec.message()));
  }
}

}  // namespace supervins
