#include "support/headless_browser.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins::test {

namespace fs = std::filesystem;

namespace {

// Runs in the copy only: collects load errors from the start, reports after the load event.
constexpr const char* kCheckScript = R"(<script>
(function () {
  const errors = [];
  window.addEventListener('error', function (e) {
    const t = e.target;
    errors.push(e.message ? 'script error: ' + e.message
                          : 'failed to load ' + (t && (t.id || t.tagName)) + ' ' + String(t && (t.src || t.href)).slice(0, 60));
  }, true);
  window.addEventListener('load', function () {
    const box = function (e) { const r = e.getBoundingClientRect(); return [r.width, r.height]; };
    const report = {
      errors: errors,
      ids: Array.from(document.querySelectorAll('[id]')).map(function (e) { return e.id; }),
      svgs: Array.from(document.querySelectorAll('svg')).map(function (s) {
        return {id: s.id, width: box(s)[0], height: box(s)[1],
                shapes: s.querySelectorAll('polyline,rect,circle,line,path').length};
      }),
      images: Array.from(document.images).map(function (i) {
        return {id: i.id, ok: i.complete && i.naturalWidth > 0, width: i.naturalWidth};
      }),
      external: Array.from(document.querySelectorAll('[src],[href]'))
                    .map(function (e) { return e.getAttribute('src') || e.getAttribute('href'); })
                    .filter(function (u) { return !(u.startsWith('data:') || u.startsWith('#')); }),
      title: document.title,
      height: document.documentElement.scrollHeight
    };
    const pre = document.createElement('pre');
    pre.id = 'supervins-page-check';
    pre.textContent = JSON.stringify(report);
    document.body.appendChild(pre);
  });
})();
</script>
)";

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Chromium's options for a page that must not reach the network: every host name fails to
// resolve, a fresh profile per call (parallel tests would otherwise share one and wait on its lock).
std::string chromiumCommand(const fs::path& chromium, const fs::path& work_dir) {
  return "timeout 180 " + shellQuote(chromium.string()) +
         " --headless --disable-gpu --no-sandbox --no-first-run --disable-extensions --hide-scrollbars"
         " --host-resolver-rules='MAP * ~NOTFOUND' --user-data-dir=" +
         shellQuote((work_dir / "chromium-profile").string());
}

std::string unescapeText(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '&') {
      bool replaced = false;
      for (const auto& [entity, ch] :
           {std::pair{"&amp;", '&'}, std::pair{"&lt;", '<'}, std::pair{"&gt;", '>'}, std::pair{"&quot;", '"'}}) {
        const std::string e(entity);
        if (text.compare(i, e.size(), e) == 0) {
          out += ch;
          i += e.size() - 1;
          replaced = true;
          break;
        }
      }
      if (replaced) continue;
    }
    out += text[i];
  }
  return out;
}

}  // namespace

std::optional<fs::path> findChromium() {
  if (const char* env = std::getenv("SUPERVINS_CHROMIUM"); env != nullptr && *env != '\0') {
    std::error_code ec;
    if (fs::is_regular_file(env, ec)) return fs::path(env);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    for (const char* name : {"chromium", "chromium-browser"}) {
      std::error_code ec;
      const fs::path candidate = fs::path(dir) / name;
      if (fs::is_regular_file(candidate, ec)) return candidate;
    }
  }
  return std::nullopt;
}

BrowserReport loadInHeadlessChromium(const fs::path& chromium, const fs::path& page, const fs::path& work_dir) {
  BrowserReport report;
  std::string html = readText(page);
  const auto head = html.find("<head>");
  if (head == std::string::npos) {
    report.failure = page.string() + " has no <head>";
    return report;
  }
  html.insert(head + 6, kCheckScript);
  const fs::path copy = work_dir / ("checked_" + page.filename().string());
  writeText(copy, html);
  const fs::path log = work_dir / "chromium.log";
  // In a subshell: runCommand sends stderr to the output, and chromium's log must stay apart from the DOM.
  const auto r =
      runCommand("(" + chromiumCommand(chromium, work_dir) +
                 " --enable-logging=stderr --v=0 --virtual-time-budget=10000 --dump-dom " +
                 shellQuote("file://" + fs::absolute(copy).string()) + " 2>" + shellQuote(log.string()) + ")");
  std::istringstream lines(readText(log));
  std::string line;
  while (std::getline(lines, line))
    if (line.find(":CONSOLE") != std::string::npos || line.find("Page load failed") != std::string::npos)
      report.console.push_back(line);
  if (r.exit_code != 0) {
    report.failure = "chromium exited with " + std::to_string(r.exit_code) + " (124: timed out); log " + log.string();
    return report;
  }
  const std::string open = "<pre id=\"supervins-page-check\">";
  const auto begin = r.output.find(open);
  const auto end = begin == std::string::npos ? begin : r.output.find("</pre>", begin);
  if (end == std::string::npos) {
    report.failure = "the checking script did not report (the page did not finish loading?); log " + log.string();
    return report;
  }
  try {
    report.page = nlohmann::json::parse(unescapeText(r.output.substr(begin + open.size(), end - begin - open.size())));
  } catch (const std::exception& e) {
    report.failure = std::string("the checking script's report does not parse: ") + e.what();
  }
  return report;
}

::testing::AssertionResult loadedCleanlyWith(const BrowserReport& report, const std::vector<std::string>& ids,
                                             const std::vector<std::string>& plots) {
  CheckList checks;
  if (!report.failure.empty()) {
    checks.expect(false, report.failure);
    return checks.result();
  }
  for (const std::string& line : report.console) checks.expect(false, "chromium: " + line);
  for (const char* key : {"errors", "external", "images", "ids", "svgs"})
    if (!report.page.contains(key)) {
      checks.expect(false, std::string("the checking script's report has no '") + key + "'");
      return checks.result();
    }
  for (const auto& e : report.page["errors"]) checks.expect(false, "page: " + e.get<std::string>());
  for (const auto& u : report.page["external"])
    checks.expect(false, "refers outside the file: " + u.get<std::string>());
  for (const auto& image : report.page["images"])
    checks.expect(image["ok"].get<bool>(), "image " + image["id"].get<std::string>() + " did not decode");
  std::vector<std::string> present;
  for (const auto& id : report.page["ids"]) present.push_back(id.get<std::string>());
  for (const std::string& id : ids)
    checks.expect(std::find(present.begin(), present.end(), id) != present.end(), "no element with id " + id);
  for (const std::string& id : plots) {
    bool found = false;
    for (const auto& svg : report.page["svgs"]) {
      if (svg["id"] != id) continue;
      found = true;
      checks.expect(svg["width"].get<double>() > 100 && svg["height"].get<double>() > 100,
                    "plot " + id + " has no size on the page");
      // Frame, axes and grid alone are about a dozen shapes; data adds more.
      checks.expect(svg["shapes"].get<int>() > 12, "plot " + id + " drew almost nothing");
    }
    checks.expect(found, "no plot (svg) with id " + id);
  }
  return checks.result();
}

bool screenshotInHeadlessChromium(const fs::path& chromium, const fs::path& page, const fs::path& png, int width,
                                  int height, const fs::path& work_dir) {
  std::error_code ec;
  fs::remove(png, ec);
  const auto r = runCommand(chromiumCommand(chromium, work_dir) + " --window-size=" + std::to_string(width) + "," +
                            std::to_string(height) + " --screenshot=" + shellQuote(png.string()) + " " +
                            shellQuote("file://" + fs::absolute(page).string()) + " 2>/dev/null >/dev/null");
  return r.exit_code == 0 && fs::exists(png);
}

}  // namespace supervins::test
