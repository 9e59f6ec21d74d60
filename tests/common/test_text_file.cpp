#include <gtest/gtest.h>

#include "supervins/common/error.h"
#include "supervins/common/text_file.h"
#include "support/test_support.h"

namespace supervins {
namespace {

TEST(TextRowReader, SplitsOnCommasAndSpacesAndSkipsComments) {
  const auto dir = test::scratchDir("rows");
  test::writeText(dir / "a.csv", "#header, x\n\n1, 2.5,3\r\n  4 5\t6\n# trailing comment\n7,8,9");
  TextRowReader rows(dir / "a.csv");
  ASSERT_TRUE(rows.next());
  EXPECT_EQ(rows.lineNumber(), 3u);
  ASSERT_EQ(rows.fieldCount(), 3u);
  EXPECT_EQ(rows.integer(0), 1);
  EXPECT_DOUBLE_EQ(rows.number(1), 2.5);
  ASSERT_TRUE(rows.next());
  EXPECT_EQ(rows.lineNumber(), 4u);
  EXPECT_DOUBLE_EQ(rows.number(2), 6.0);
  ASSERT_TRUE(rows.next());
  EXPECT_EQ(rows.lineNumber(), 6u);
  EXPECT_EQ(rows.integer(2), 9);
  EXPECT_FALSE(rows.next());
}

TEST(TextRowReader, ErrorsNameFileLineAndColumn) {
  const auto dir = test::scratchDir("rows");
  test::writeText(dir / "b.csv", "1,2\n3,x\n4,,5\n6,nan\n");
  TextRowReader rows(dir / "b.csv");
  ASSERT_TRUE(rows.next());
  ASSERT_TRUE(rows.next());
  try {
    rows.number(1);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.csv:2: column 2: 'x' is not a number"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rows.next(), InputError);  // ",," on line 3
}

TEST(TextRowReader, RejectsNonFiniteNumbers) {
  const auto dir = test::scratchDir("rows");
  test::writeText(dir / "c.csv", "6,nan\n7,inf\n");
  TextRowReader rows(dir / "c.csv");
  ASSERT_TRUE(rows.next());
  EXPECT_THROW(rows.number(1), InputError);
  ASSERT_TRUE(rows.next());
  EXPECT_THROW(rows.number(1), InputError);
}

TEST(TextRowReader, MissingFileIsAnInputError) {
  EXPECT_THROW(TextRowReader("/nonexistent/file.csv"), InputError);
  EXPECT_THROW(TextRowReader(test::scratchDir("dir")), InputError);
}

TEST(TextRowReader, ExpectFieldsReportsCounts) {
  const auto dir = test::scratchDir("rows");
  test::writeText(dir / "d.csv", "1 2 3\n");
  TextRowReader rows(dir / "d.csv");
  ASSERT_TRUE(rows.next());
  EXPECT_NO_THROW(rows.expectFields(3));
  EXPECT_NO_THROW(rows.expectFields(2, true));
  EXPECT_THROW(rows.expectFields(8), InputError);
  EXPECT_THROW(rows.field(3), InputError);
}

}  // namespace
}  // namespace supervins
