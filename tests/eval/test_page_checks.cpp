// The headless-Chromium page check the report tests rely on (tests/support/headless_browser.h)
// can fail: a page with a broken image, a missing file, an outside link, a script error and a
// missing plot is caught on every count; a clean page passes.

#include <gtest/gtest.h>

#include "support/headless_browser.h"
#include "support/test_support.h"

namespace supervins {
namespace {

TEST(PageChecks, ABrokenPageFailsOnEveryCountAndACleanOnePasses) {
  SUPERVINS_REQUIRE_CHROMIUM(chromium);
  const auto dir = test::scratchDir("pages");
  const std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"plot-a\" width=\"300\" height=\"200\">" + [] {
    std::string shapes;
    for (int i = 0; i < 20; ++i) shapes += "<line x1=\"0\" y1=\"" + std::to_string(i * 10) + "\" x2=\"300\" y2=\"0\"/>";
    return shapes;
  }() + "</svg>";
  test::writeText(dir / "clean.html", "<!DOCTYPE html><html><head><title>t</title></head><body><h1 id=\"top\">x</h1>" +
                                          svg + "</body></html>");
  test::writeText(dir / "broken.html",
                  "<!DOCTYPE html><html><head><title>t</title></head><body>"
                  "<img id=\"bad-data\" src=\"data:image/jpeg;base64,AAAA\">"
                  "<img id=\"missing\" src=\"missing.png\">"
                  "<a href=\"https://example.org/\">out</a>"
                  "<script>console.error('boom'); undefinedFunction();</script>" +
                      svg + "</body></html>");

  const auto clean = test::loadInHeadlessChromium(chromium, dir / "clean.html", dir);
  EXPECT_TRUE(test::loadedCleanlyWith(clean, {"top"}, {"plot-a"}));

  const auto broken = test::loadInHeadlessChromium(chromium, dir / "broken.html", dir);
  const ::testing::AssertionResult r = test::loadedCleanlyWith(broken, {"top"}, {"plot-a", "plot-b"});
  ASSERT_FALSE(r);
  const std::string message = r.message();
  for (const char* says : {"image bad-data did not decode", "image missing did not decode", "https://example.org/",
                           "boom", "undefinedFunction", "no element with id top", "no plot (svg) with id plot-b"})
    EXPECT_NE(message.find(says), std::string::npos) << says << " not in:" << message;
}

}  // namespace
}  // namespace supervins
