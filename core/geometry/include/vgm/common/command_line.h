// How vgm's programs parse their command line (with CLI11, kept out of this header): --help and
// --version print and exit 0; any usage error prints CLI11's message and exits 2, vgm's code for
// bad usage (docs/interfaces.md §5), not CLI11's own 100-odd codes.
#pragma once

#include <optional>

namespace vgm {

// `ParseError` is CLI::ParseError: ParseCommandLine<CLI::ParseError>(app, argc, argv). Nothing to
// go on; else the exit code.
template <typename ParseError, typename App>
std::optional<int> ParseCommandLine(App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
}

}  // namespace vgm
