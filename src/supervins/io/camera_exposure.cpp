#include "supervins/io/camera_exposure.h"

#include <iterator>
#include <string>

#include <fmt/format.h>

#include "supervins/common/text_file.h"
#include "supervins/io/atomic_file.h"

namespace supervins {

void writeCameraExposures(const std::filesystem::path& path, const std::vector<FrameExposure>& rows) {
  std::string text = "#timestamp [ns],exposure [ns],gain\n";
  for (const auto& r : rows) fmt::format_to(std::back_inserter(text), "{},{},{}\n", r.t, r.exposure, r.gain);
  writeFileAtomically(path,
                      [&](std::ostream& out) { out.write(text.data(), static_cast<std::streamsize>(text.size())); });
}

std::vector<FrameExposure> readCameraExposures(const std::filesystem::path& path) {
  TextRowReader reader(path);
  std::vector<FrameExposure> rows;
  while (reader.next()) {
    reader.expectFields(3);
    FrameExposure r;
    r.t = reader.integer(0);
    r.exposure = reader.integer(1);
    r.gain = reader.number(2);
    if (r.exposure <= 0) reader.fail(fmt::format("exposure must be positive, found {} ns", r.exposure));
    if (!(r.gain > 0.0)) reader.fail(fmt::format("gain must be positive, found {}", r.gain));
    if (!rows.empty() && r.t <= rows.back().t) reader.fail("time stamps must increase");
    rows.push_back(r);
  }
  return rows;
}

}  // namespace supervins
