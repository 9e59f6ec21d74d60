#pragma once
// The pieces the HTML pages share (the run report, the comparison of several estimates): the
// page frame with its inline style sheet, statistics tables, the series colours. Pages are
// static and self-contained: inline CSS and SVG, images as data URIs, no scripts, no network.

#include <string>

#include "supervins/eval/error_statistics.h"

namespace supervins::eval {

/// <!DOCTYPE html> ... <body>, with the shared style sheet.
std::string htmlPageStart(const std::string& title);
/// The footer line and </body></html>.
std::string htmlPageEnd(const std::string& written_by);

/// The header row of a statistics table (rmse, mean, median, std, min, max, n) and one row.
std::string statisticsTableStart(const std::string& id = "");
std::string statisticsTableRow(const std::string& name, const ErrorStatistics& statistics);

/// A colour per series, the same order everywhere (matplotlib's tab10 without the grey).
const char* seriesColor(std::size_t index);
inline constexpr const char* kGroundTruthColor = "#222222";

}  // namespace supervins::eval
