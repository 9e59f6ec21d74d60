#pragma once
// Line-oriented reader for the numeric text files the field uses (EuRoC CSV, TUM, KITTI):
// fields separated by commas and/or whitespace, '#' comment lines, blank lines, CRLF endings.
// Every conversion error names the file, the line and the column.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "supervins/common/time.h"

namespace supervins {

class TextRowReader {
 public:
  /// Throws InputError when the file is missing or cannot be opened.
  explicit TextRowReader(const std::filesystem::path& path);

  /// Advances to the next data row; false at the end of the file.
  bool next();

  std::size_t lineNumber() const { return line_number_; }
  std::size_t fieldCount() const { return fields_.size(); }
  std::string_view field(std::size_t i) const;
  const std::string& path() const { return path_; }

  /// Throws unless the row has exactly `n` fields (or at least `n` when `at_least`).
  void expectFields(std::size_t n, bool at_least = false) const;

  enum class NonFinite { kReject, kAccept };
  /// Floating-point number in column i; finite unless kAccept (a sensor reading that a
  /// consumer screens itself, e.g. the estimator's IMU fault handling; text that is no number
  /// is rejected either way).
  double number(std::size_t i, NonFinite non_finite = NonFinite::kReject) const;
  /// Integer in column i (e.g. an EuRoC nanosecond time stamp).
  std::int64_t integer(std::size_t i) const;
  /// Decimal seconds in column i, converted exactly to nanoseconds.
  TimestampNs seconds(std::size_t i) const;

  /// Throws InputError("file:line: what").
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::string path_;
  std::ifstream stream_;
  std::string line_;
  std::vector<std::string_view> fields_;
  std::size_t line_number_ = 0;
};

}  // namespace supervins
