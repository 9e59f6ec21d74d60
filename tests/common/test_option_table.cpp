// The declarative key table (common/option_table.h): one row per key reads, bounds, lists and
// names the keys of an options struct.

#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/common/option_table.h"
#include "support/test_support.h"

namespace supervins {
namespace {

enum class Mode { kA, kB };

struct Settings {
  int count = 5;
  double rate = 2.5;
  bool on = true;
  std::string weights;
  Mode mode = Mode::kA;
  struct Inner {
    double sigma = 0.1;
  } inner;
};


OptionTable<Settings> table() {
  OptionTable<Settings::Inner> inner;
  inner.number("ns.sigma", SV_FIELD(sigma), Bounds::positive(), "m", "a sigma");
  OptionTable<Settings> t;
  t.number("count", SV_FIELD(count), Bounds::closed(1, 10), "", "a count").required();
  t.number("rate", SV_FIELD(rate), Bounds::positiveAtMost(100.0), "Hz", "a rate");
  t.number("window", SV_FIELD(count), Bounds::closed(3, 15).oddOnly(), "px", "an odd window");
  t.flag("on", SV_FIELD(on), "a switch");
  t.text("weights", SV_FIELD(weights), "a path", true);
  t.choice("mode", SV_FIELD(mode), std::vector<std::pair<std::string, Mode>>{{"a", Mode::kA}, {"b", Mode::kB}},
           "a mode");
  t.include(inner, SV_FIELD(inner));
  return t;
}


YamlFile yamlOf(const std::string& name, const std::string& text) {
  const auto dir = test::scratchDir("option_table");
  test::writeText(dir / name, "%YAML:1.0\n" + text);
  return YamlFile(dir / name);
}

std::string refusalOf(const std::string& text) {
  Settings s;
  try {
    table().read(yamlOf("bad.yaml", text), s);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(OptionTable, ReadsTheKeysAFileHasAndNamesTheirSource) {
  const YamlFile yaml = yamlOf("ok.yaml", "count: 7\non: 0\nweights: w/sp.safetensors\nmode: b\nns.sigma: 0.25\n");
  Settings s;
  const OptionSources sources = table().read(yaml, s);
  EXPECT_EQ(s.count, 7);
  EXPECT_FALSE(s.on);
  EXPECT_EQ(s.weights, (std::filesystem::path(yaml.path()).parent_path() / "w/sp.safetensors").string());
  EXPECT_EQ(s.mode, Mode::kB);
  EXPECT_EQ(s.inner.sigma, 0.25);
  EXPECT_EQ(s.rate, 2.5);  // not in the file: the default
  const auto values = table().values(s, sources);
  ASSERT_EQ(values.size(), 7u);
  EXPECT_EQ(values[0].key, "count");
  EXPECT_EQ(values[0].source, "file");
  EXPECT_EQ(values[1].key, "rate");
  EXPECT_EQ(values[1].value, "2.5");
  EXPECT_EQ(values[1].source, "default");
  EXPECT_EQ(values[1].bounds, "(0, 100]");
  EXPECT_EQ(values[5].value, "b");
  EXPECT_EQ(values[6].key, "ns.sigma");
  EXPECT_EQ(values[6].unit, "m");
}

TEST(OptionTable, ARefusalNamesTheFileTheKeyAndTheBound) {
  EXPECT_NE(refusalOf("count: 11\n").find("'count': must be within [1, 10], found 11"), std::string::npos)
      << refusalOf("count: 11\n");
  EXPECT_NE(refusalOf("count: 5\nrate: 0\n").find("'rate': must be within (0, 100] Hz, found 0"), std::string::npos)
      << refusalOf("count: 5\nrate: 0\n");
  EXPECT_NE(refusalOf("count: 5\nwindow: 4\n").find("'window': must be odd and within [3, 15] px, found 4"),
            std::string::npos)
      << refusalOf("count: 5\nwindow: 4\n");
  EXPECT_NE(refusalOf("count: 5\nns.sigma: -1\n").find("'ns.sigma': must be positive (> 0 m), found -1"), std::string::npos)
      << refusalOf("count: 5\nns.sigma: -1\n");
  EXPECT_NE(refusalOf("count: 5\nmode: c\n").find("'mode': must be a or b, found 'c'"), std::string::npos)
      << refusalOf("count: 5\nmode: c\n");
  EXPECT_NE(refusalOf("count: 5\non: yes\n").find("'on': expected 0 or 1"), std::string::npos)
      << refusalOf("count: 5\non: yes\n");
  EXPECT_NE(refusalOf("rate: 3\n").find("'count': missing"), std::string::npos) << refusalOf("rate: 3\n");
  EXPECT_NE(refusalOf("count: 11\n").find("bad.yaml"), std::string::npos) << refusalOf("count: 11\n");
  // The same bounds check a struct built in code.
  Settings s;
  s.inner.sigma = 0.0;
  try {
    table().check(s, "test settings");
    ADD_FAILURE() << "sigma 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'ns.sigma'"), std::string::npos) << e.what();
  }
}

TEST(OptionTable, BoundsAcceptWhatTheySayAndNothingElse) {
  EXPECT_TRUE(Bounds::closed(1, 10).contains(1));
  EXPECT_TRUE(Bounds::closed(1, 10).contains(10));
  EXPECT_FALSE(Bounds::closed(1, 10).contains(10.5));
  EXPECT_FALSE(Bounds::positive().contains(0.0));
  EXPECT_FALSE(Bounds::positive().contains(std::nan("")));
  EXPECT_FALSE(Bounds::closed(0, 1).contains(std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(Bounds::closed(64, 100).orZero().contains(0));
  EXPECT_FALSE(Bounds::closed(64, 100).orZero().contains(10));
  EXPECT_EQ(Bounds::closed(64, 100).orZero().text(), "0 or [64, 100]");
  EXPECT_TRUE(Bounds::closed(3, 15).oddOnly().contains(5));
  EXPECT_FALSE(Bounds::closed(3, 15).oddOnly().contains(6));
  EXPECT_EQ(Bounds::nonNegative().text(), ">= 0");
}

TEST(OptionTable, AnUnknownKeyIsMatchedToTheClosestKnownOne) {
  const std::vector<std::string> known = {"max_cnt", "min_dist", "estimator.init.min_parallax_px", "F_threshold"};
  EXPECT_EQ(closestKey("max_cnnt", known), "max_cnt");
  EXPECT_EQ(closestKey("f_threshold", known), "F_threshold");  // case alone
  EXPECT_EQ(closestKey("estimator.init.min_paralax_px", known), "estimator.init.min_parallax_px");
  EXPECT_EQ(closestKey("completely_different", known), "");  // no suggestion beats a wrong one
  EXPECT_EQ(closestKey("ab", known), "");
}

TEST(OptionTable, AKeyTwiceIsAProgrammingError) {
  OptionTable<Settings> t;
  t.number("count", [](auto& c) -> auto& { return c.count; }, Bounds::any(), "", "");
  EXPECT_THROW(t.number("count", [](auto& c) -> auto& { return c.count; }, Bounds::any(), "", ""), std::logic_error);
}

}  // namespace
}  // namespace supervins
