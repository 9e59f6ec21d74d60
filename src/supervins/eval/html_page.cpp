#include "supervins/eval/html_page.h"

#include <array>

#include <fmt/format.h>

#include "supervins/eval/svg_plot.h"

namespace supervins::eval {

std::string htmlPageStart(const std::string& title) {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>{}</title>\n"
      "<style>body{{font-family:sans-serif;max-width:1340px;margin:24px auto;padding:0 12px;color:#222}}"
      "table{{border-collapse:collapse;margin:12px 0}}td,th{{border:1px solid #ccc;padding:4px 10px;text-align:right}}"
      "th{{background:#f4f4f4}}td.l,th.l{{text-align:left}}.figs{{display:flex;flex-wrap:wrap;gap:12px}}"
      ".figs svg{{border:1px solid #ddd}}code{{background:#f4f4f4;padding:1px 4px}}"
      "pre{{background:#f8f8f8;border:1px solid #ddd;padding:8px;overflow:auto;max-height:420px}}"
      "section{{margin-top:28px}}h2{{border-bottom:2px solid #ddd;padding-bottom:4px}}"
      ".warn{{background:#fff3cd;border:1px solid #e0c060;padding:6px 10px}}"
      ".frames{{display:flex;flex-wrap:wrap;gap:14px}}.frames figure{{margin:0}}"
      ".frames img{{border:1px solid #ccc;display:block}}figcaption{{font-size:13px;max-width:480px}}"
      "nav a{{margin-right:14px}}</style></head><body>\n",
      escapeXml(title));
}

std::string htmlPageEnd(const std::string& written_by) {
  return fmt::format("<p style=\"color:#888\">Written by <code>{}</code>.</p>\n</body></html>\n",
                     escapeXml(written_by));
}

std::string statisticsTableStart(const std::string& id) {
  return fmt::format(
      "<table{}><tr><th></th><th>rmse</th><th>mean</th><th>median</th><th>std</th><th>min</th><th>max</th><th>n</th>"
      "</tr>\n",
      id.empty() ? "" : fmt::format(" id=\"{}\"", escapeXml(id)));
}

std::string statisticsTableRow(const std::string& name, const ErrorStatistics& s) {
  return fmt::format(
      "<tr><th class=\"l\">{}</th><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td><td>{:.6f}</td>"
      "<td>{:.6f}</td><td>{}</td></tr>\n",
      escapeXml(name), s.rmse, s.mean, s.median, s.std, s.min, s.max, s.count);
}

const char* seriesColor(std::size_t index) {
  static constexpr std::array<const char*, 9> kColors = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd",
                                                         "#8c564b", "#e377c2", "#bcbd22", "#17becf"};
  return kColors[index % kColors.size()];
}

}  // namespace supervins::eval
