// Small strict text helpers shared by the parsers: numbers must be whole, finite tokens.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vgm {

std::string_view Trim(std::string_view s);
std::vector<std::string_view> SplitWhitespace(std::string_view s);
std::vector<std::string_view> Split(std::string_view s, char separator);

// The whole token as a double, or nothing (empty, trailing characters, out of range).
// Non-finite spellings ("nan", "inf") parse, so callers can say "not finite" precisely.
std::optional<double> ParseDouble(std::string_view token);
std::optional<long> ParseInteger(std::string_view token);

// Shortest text that reads back as exactly the same double.
std::string FormatDouble(double value);

// The whole file, or nothing if it cannot be read.
std::optional<std::string> ReadFile(const std::string& path);
// Writes atomically enough for a tool: to path.tmp, then renamed over path.
bool WriteFile(const std::string& path, const std::string& contents);

}  // namespace vgm

#include "vgm/common/status.h"

namespace vgm {

// The same, as a Status naming the file.
Status WriteTextFile(const std::string& path, const std::string& contents);
// Creates dir and its parents; a Status naming the folder if it cannot.
Status MakeDirectories(const std::string& dir);

// A comma-separated list of `count` finite numbers given to a command-line option, e.g.
// "--near 312.5,240"; the error names the option and the entry.
StatusOr<std::vector<double>> ParseNumberList(const std::string& option, std::string_view text,
                                              size_t count);

}  // namespace vgm
