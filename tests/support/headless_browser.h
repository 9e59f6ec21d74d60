#pragma once
// Loading a generated HTML page in headless Chromium (Debian's `chromium`, installed by
// scripts/install_deps.sh), as a person opening it would, with the network cut off: the page must
// load with no errors, every image must decode, nothing may come from outside the file, and the
// sections and plots must be there. A copy of the page gets a small checking script (the page
// itself has none) that reports, once the page has loaded, what the browser made of it.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace supervins::test {

/// $SUPERVINS_CHROMIUM, else `chromium` or `chromium-browser` on the PATH.
std::optional<std::filesystem::path> findChromium();

struct BrowserReport {
  std::string failure;  ///< why there is no report (chromium failed, timed out, the script did not run)
  /// {errors: [...], ids: [...], svgs: [{id, width, height, shapes}], images: [{id, ok, width}],
  ///  external: [...], title, height}
  nlohmann::json page;
  /// Console messages and load failures from chromium's log.
  std::vector<std::string> console;
};

/// Loads `page` (a copy with the checking script, in `work_dir`) with `chromium`.
BrowserReport loadInHeadlessChromium(const std::filesystem::path& chromium, const std::filesystem::path& page,
                                     const std::filesystem::path& work_dir);

/// The page loaded with no error and no console message, every image decoded, nothing external
/// was referenced, every id in `ids` exists, and every <svg> with an id in `plots` has a size and
/// drew something.
::testing::AssertionResult loadedCleanlyWith(const BrowserReport& report, const std::vector<std::string>& ids,
                                             const std::vector<std::string>& plots);

/// Writes a PNG screenshot of `page` (width x height CSS pixels); false when chromium failed.
bool screenshotInHeadlessChromium(const std::filesystem::path& chromium, const std::filesystem::path& page,
                                  const std::filesystem::path& png, int width, int height,
                                  const std::filesystem::path& work_dir);

}  // namespace supervins::test

/// Skips the current test with a message when headless Chromium is not installed; otherwise
/// defines `variable` as its path.
#define SUPERVINS_REQUIRE_CHROMIUM(variable)                                                         \
  const auto variable##_optional = ::supervins::test::findChromium();                                \
  if (!variable##_optional)                                                                          \
    GTEST_SKIP() << "headless Chromium is not installed (scripts/install_deps.sh installs Debian's " \
                    "chromium): the page is not rendered";                                           \
  const std::filesystem::path variable = *variable##_optional
