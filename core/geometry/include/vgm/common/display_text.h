// Text that people type and other people read: target names and the reasons of decisions.
// Two different texts must never print the same, and nothing typed may steer a terminal, so
// the rules refuse what cannot be seen or changes how what follows is shown.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "vgm/common/status.h"

namespace vgm {

// Free text (a reason): valid UTF-8 of min_chars to max_chars code points, without control
// characters (C0 but for none, DEL, C1), line or paragraph separators, invisible characters
// (zero-width spaces and joiners, the BOM, soft hyphen, variation selectors, tag characters)
// or bidirectional controls, and without leading or trailing spaces. The error names the field
// and the first offending character (its position and U+ code).
Status CheckDisplayText(std::string_view field, std::string_view text, size_t min_chars,
                        size_t max_chars);

// A name (a target's): 1 to max_chars characters of printable ASCII (letters, digits and
// punctuation, single spaces inside), so that no two names look alike in any font: a Cyrillic
// 'а' and a Latin 'a', or a no-break space and a space, print the same.
Status CheckName(std::string_view field, std::string_view text, size_t max_chars);

}  // namespace vgm
