#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/common/yaml_file.h"
#include "support/test_support.h"

namespace supervins {
namespace {

TEST(YamlFile, ReadsOpenCvStyleFiles) {
  const auto dir = test::scratchDir("yaml");
  test::writeText(dir / "a.yaml",
                  "%YAML:1.0\n---\nrate: 20\nname: cam\nlist: [1, 2.5, 3]\n"
                  "M: !!opencv-matrix\n  rows: 2\n  cols: 2\n  dt: d\n  data: [1, 2, 3, 4]\n");
  const YamlFile yaml(dir / "a.yaml");
  EXPECT_EQ(yaml.getInt("rate"), 20);
  EXPECT_DOUBLE_EQ(yaml.getDouble("rate"), 20.0);
  EXPECT_EQ(yaml.getString("name"), "cam");
  EXPECT_EQ(yaml.getDoubles("list", 3)[1], 2.5);
  const Eigen::MatrixXd m = yaml.getMatrix("M", 2, 2);
  EXPECT_EQ(m(1, 0), 3.0);
  EXPECT_EQ(yaml.getDouble("missing", 7.0), 7.0);
}

TEST(YamlFile, ErrorsNameTheKey) {
  const auto dir = test::scratchDir("yaml");
  test::writeText(dir / "b.yaml", "a: text\nlist: [1, 2]\nM: {rows: 3, cols: 3, data: [1, 2]}\n");
  const YamlFile yaml(dir / "b.yaml");
  try {
    yaml.getDouble("a");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'a'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(yaml.getDouble("nope"), ConfigError);
  EXPECT_THROW(yaml.getDoubles("list", 4), ConfigError);
  EXPECT_THROW(yaml.getMatrix("M", 3, 3), ConfigError);
  EXPECT_THROW(yaml.getMatrix("M", 4, 4), ConfigError);
}

TEST(YamlFile, SyntaxErrorGivesLine) {
  const auto dir = test::scratchDir("yaml");
  test::writeText(dir / "c.yaml", "a: 1\nb: [1, 2\nc: 3\n");
  try {
    YamlFile yaml(dir / "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.yaml:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(YamlFile(dir / "none.yaml"), ConfigError);
}

TEST(YamlFile, ARepeatedKeyIsRefusedWithBothLines) {
  const auto dir = test::scratchDir("yaml");
  test::writeText(dir / "d.yaml", "%YAML:1.0\nmax_cnt: 150\nmin_dist: 20\nmax_cnt: 300\n");
  try {
    YamlFile yaml(dir / "d.yaml");
    FAIL() << "a config that sets max_cnt twice was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("d.yaml:4"), std::string::npos) << what;
    EXPECT_NE(what.find("'max_cnt'"), std::string::npos) << what;
    EXPECT_NE(what.find("line 2"), std::string::npos) << what;
  }
  // Nested maps too (e.g. a matrix written with two `data` entries).
  test::writeText(dir / "e.yaml", "M:\n  rows: 1\n  cols: 1\n  data: [1]\n  data: [2]\n");
  EXPECT_THROW(YamlFile(dir / "e.yaml"), InputError);
  // The same key in two different maps is fine.
  test::writeText(dir / "f.yaml", "A: {rows: 1, cols: 1, data: [1]}\nB: {rows: 1, cols: 1, data: [2]}\n");
  EXPECT_NO_THROW(YamlFile(dir / "f.yaml"));
}

}  // namespace
}  // namespace supervins
