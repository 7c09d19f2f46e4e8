// The numeric CSV files of docs/interfaces.md §4: a header line naming the columns, then one row of
// finite numbers per line. Every bad row is an error naming the source and line.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "vgm/common/status.h"

namespace vgm {

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<int> line_numbers;  // the 1-based source line of each row

  std::string Where(size_t row, const std::string& source) const {
    return source + ":" + std::to_string(line_numbers[row]);
  }
};

// Reads a table whose header must be exactly `expected_columns`.
StatusOr<CsvTable> ParseCsv(const std::string& text, const std::string& source,
                            const std::vector<std::string>& expected_columns);
StatusOr<CsvTable> ReadCsv(std::istream& in, const std::string& source,
                           const std::vector<std::string>& expected_columns);

std::string FormatCsvHeader(const std::vector<std::string>& columns);
std::string FormatCsvRow(const double* values, size_t count);

std::vector<std::string> JointColumns(int num_joints);  // q1,...,qN

}  // namespace vgm
