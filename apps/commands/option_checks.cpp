#include "commands/option_checks.h"

#include <fmt/format.h>

#include "supervins/io/atomic_file.h"

namespace supervins::app {

CLI::Validator writableOutputFile() {
  return CLI::Validator(
      [](std::string& value) {
        const auto problem = outputPathProblem(value);
        return problem ? fmt::format("{}: {}", value, *problem) : std::string();
      },
      "FILE", "writable output file");
}

CLI::Validator writableOutputFolder() {
  return CLI::Validator(
      [](std::string& value) {
        const auto problem = outputFolderProblem(value);
        return problem ? fmt::format("{}: {}", value, *problem) : std::string();
      },
      "DIR", "writable output folder");
}

CLI::Validator numberWithin(double lo, double hi, const std::string& unit) {
  const std::string range = fmt::format("[{}, {}]{}", lo, hi, unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [lo, hi, range](std::string& value) {
        double number = 0.0;
        if (!CLI::detail::lexical_cast(value, number)) return fmt::format("'{}' is not a number", value);
        // Written so that NaN fails: it compares false with everything.
        if (!(number >= lo && number <= hi)) return fmt::format("{} is not within {}", value, range);
        return std::string();
      },
      fmt::format("NUMBER in {}", range), "number within");
}

void requireWritableOutput(const std::filesystem::path& path, const std::string& option) {
  if (const auto problem = outputPathProblem(path))
    throw CLI::ValidationError(option, fmt::format("{}: {}", path.string(), *problem));
}

}  // namespace supervins::app
