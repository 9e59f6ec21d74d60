#include "supervins/common/text_file.h"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "supervins/common/error.h"

namespace supervins {

namespace {
bool isSeparator(char c) {
  return c == ',' || c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}
}  // namespace

TextRowReader::TextRowReader(const std::filesystem::path& path) : path_(path.string()) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path_, 0, "file does not exist");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path_, 0, "is a directory, expected a file");
  stream_.open(path, std::ios::binary);
  if (!stream_) throw InputError(path_, 0, "cannot open file for reading");
}

bool TextRowReader::next() {
  while (std::getline(stream_, line_)) {
    ++line_number_;
    fields_.clear();
    const std::string_view text(line_);
    std::size_t i = 0;
    while (i < text.size() && isSeparator(text[i])) ++i;
    if (i == text.size() || text[i] == '#') continue;
    while (i < text.size()) {
      std::size_t j = i;
      while (j < text.size() && !isSeparator(text[j])) ++j;
      fields_.push_back(text.substr(i, j - i));
      // A comma between two fields counts once; ",," leaves an empty field, which is an error.
      bool seen_comma = false;
      while (j < text.size() && isSeparator(text[j])) {
        if (text[j] == ',') {
          if (seen_comma) fail("empty field between two commas");
          seen_comma = true;
        }
        ++j;
      }
      i = j;
    }
    return true;
  }
  if (stream_.bad()) fail("read error");
  return false;
}

std::string_view TextRowReader::field(std::size_t i) const {
  if (i >= fields_.size()) fail(fmt::format("expected at least {} fields, found {}", i + 1, fields_.size()));
  return fields_[i];
}

void TextRowReader::expectFields(std::size_t n, bool at_least) const {
  if (fields_.size() == n || (at_least && fields_.size() > n)) return;
  fail(fmt::format("expected {}{} fields, found {}", at_least ? "at least " : "", n, fields_.size()));
}

double TextRowReader::number(std::size_t i, NonFinite non_finite) const {
  const std::string_view text = field(i);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    fail(fmt::format("column {}: '{}' is not a number", i + 1, text));
  if (non_finite == NonFinite::kReject && !std::isfinite(value))
    fail(fmt::format("column {}: value '{}' is not finite", i + 1, text));
  return value;
}

std::int64_t TextRowReader::integer(std::size_t i) const {
  const std::string_view text = field(i);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range) fail(fmt::format("column {}: '{}' is out of range", i + 1, text));
  if (ec != std::errc() || end != text.data() + text.size())
    fail(fmt::format("column {}: '{}' is not an integer", i + 1, text));
  return value;
}

TimestampNs TextRowReader::seconds(std::size_t i) const {
  const std::string_view text = field(i);
  const auto value = parseSeconds(text);
  if (!value) fail(fmt::format("column {}: '{}' is not a time in seconds", i + 1, text));
  return *value;
}

void TextRowReader::fail(const std::string& what) const {
  throw InputError(path_, line_number_, what);
}

}  // namespace supervins
