#include "vgm/io/csv.h"

#include <cmath>
#include <sstream>

#include "vgm/io/text.h"

namespace vgm {

StatusOr<CsvTable> ParseCsv(const std::string& text, const std::string& source,
                            const std::vector<std::string>& expected_columns) {
  auto lines = Split(text, '\n');
  // A final newline leaves one empty piece; blank lines at the very end carry nothing.
  while (!lines.empty() && Trim(lines.back()).empty()) lines.pop_back();
  if (lines.empty()) {
    return InvalidInput(source + ": empty; expected the header '" +
                        FormatCsvHeader(expected_columns) + "'");
  }
  CsvTable table;
  for (auto name : Split(lines[0], ',')) table.columns.emplace_back(Trim(name));
  if (table.columns != expected_columns) {
    return InvalidInput(source + ":1: expected the header '" + FormatCsvHeader(expected_columns) +
                        "', got '" + std::string(Trim(lines[0])) + "'");
  }
  const size_t width = expected_columns.size();
  for (size_t i = 1; i < lines.size(); ++i) {
    const int line_number = static_cast<int>(i) + 1;
    const std::string where = source + ":" + std::to_string(line_number);
    if (Trim(lines[i]).empty()) return InvalidInput(where + ": empty row");
    const auto cells = Split(lines[i], ',');
    if (cells.size() != width) {
      return InvalidInput(where + ": expected " + std::to_string(width) + " columns, got " +
                          std::to_string(cells.size()));
    }
    std::vector<double> row(width);
    for (size_t k = 0; k < width; ++k) {
      const auto value = ParseDouble(cells[k]);
      if (!value) {
        return InvalidInput(where + ": column '" + expected_columns[k] + "': '" +
                            std::string(Trim(cells[k])) + "' is not a number");
      }
      if (!std::isfinite(*value)) {
        return InvalidInput(where + ": column '" + expected_columns[k] + "': '" +
                            std::string(Trim(cells[k])) + "' is not finite");
      }
      row[k] = *value;
    }
    table.rows.push_back(std::move(row));
    table.line_numbers.push_back(line_number);
  }
  return table;
}

StatusOr<CsvTable> ReadCsv(std::istream& in, const std::string& source,
                           const std::vector<std::string>& expected_columns) {
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return InvalidInput(source + ": read error");
  return ParseCsv(text.str(), source, expected_columns);
}

std::string FormatCsvHeader(const std::vector<std::string>& columns) {
  std::string out;
  for (size_t i = 0; i < columns.size(); ++i) out += (i ? "," : "") + columns[i];
  return out;
}

std::string FormatCsvRow(const double* values, size_t count) {
  std::string out;
  for (size_t i = 0; i < count; ++i) {
    if (i) out += ',';
    out += FormatDouble(values[i]);
  }
  out += '\n';
  return out;
}

std::vector<std::string> JointColumns(int num_joints) {
  std::vector<std::string> out;
  for (int i = 1; i <= num_joints; ++i) out.push_back("q" + std::to_string(i));
  return out;
}

}  // namespace vgm
