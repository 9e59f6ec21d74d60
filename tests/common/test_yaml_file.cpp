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

}  // namespace
}  // namespace supervins
