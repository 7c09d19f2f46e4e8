#include "vgm/io/csv.h"

#include <gtest/gtest.h>

namespace vgm {
namespace {

void ExpectRejected(const std::string& text, const std::string& needle) {
  const auto table = ParseCsv(text, "points.csv", {"x", "y", "z"});
  ASSERT_FALSE(table.ok()) << "accepted: " << text;
  EXPECT_EQ(table.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(table.status().message().find(needle), std::string::npos)
      << table.status().message() << "\nexpected: " << needle;
}

TEST(CsvRead, ReadsRowsWithTheirLineNumbers) {
  const auto table =
      ParseCsv("x,y,z\r\n1,2,3\r\n-4.5e-3, +5 ,6\n\n", "points.csv", {"x", "y", "z"});
  ASSERT_TRUE(table.ok()) << table.status().message();
  ASSERT_EQ(table->rows.size(), 2u);
  EXPECT_EQ(table->rows[1][0], -4.5e-3);
  EXPECT_EQ(table->rows[1][1], 5.0);
  EXPECT_EQ(table->line_numbers[1], 3);
  EXPECT_EQ(table->Where(1, "points.csv"), "points.csv:3");
}

TEST(CsvRead, AcceptsAHeaderWithoutRows) {
  const auto table = ParseCsv("x,y,z\n", "points.csv", {"x", "y", "z"});
  ASSERT_TRUE(table.ok());
  EXPECT_TRUE(table->rows.empty());
}

TEST(CsvRead, RejectsEachBadRowNamingFileAndLine) {
  ExpectRejected("", "points.csv: empty; expected the header 'x,y,z'");
  ExpectRejected("u,v\n1,2\n", "points.csv:1: expected the header 'x,y,z', got 'u,v'");
  ExpectRejected("x,y,z\n1,2,3\n1,2\n", "points.csv:3: expected 3 columns, got 2");
  ExpectRejected("x,y,z\n1,2,3,4\n", "points.csv:2: expected 3 columns, got 4");
  ExpectRejected("x,y,z\n1,two,3\n", "points.csv:2: column 'y': 'two' is not a number");
  ExpectRejected("x,y,z\n1,2,nan\n", "points.csv:2: column 'z': 'nan' is not finite");
  ExpectRejected("x,y,z\n1,2,-inf\n", "column 'z': '-inf' is not finite");
  ExpectRejected("x,y,z\n1,2,\n", "column 'z': '' is not a number");
  ExpectRejected("x,y,z\n1,2,3\n\n4,5,6\n", "points.csv:3: empty row");
}

TEST(CsvWrite, WritesRoundTripPrecision) {
  const double values[3] = {0.1, -1.0 / 3.0, 1e-300};
  const std::string row = FormatCsvRow(values, 3);
  const auto table = ParseCsv("x,y,z\n" + row, "out", {"x", "y", "z"});
  ASSERT_TRUE(table.ok());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(table->rows[0][i], values[i]);
  EXPECT_EQ(FormatCsvHeader(JointColumns(3)), "q1,q2,q3");
}

}  // namespace
}  // namespace vgm
