#include "vgm/common/display_text.h"

#include <cstdint>
#include <cstdio>
#include <optional>

namespace vgm {
namespace {

std::string Code(uint32_t c) {
  char text[16];
  std::snprintf(text, sizeof(text), "U+%04X", static_cast<unsigned>(c));
  return text;
}

// The next code point of valid UTF-8 (shortest form, no surrogates, at most U+10FFFF).
std::optional<uint32_t> NextCodePoint(std::string_view s, size_t* i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = byte(*i);
  int length = 0;
  uint32_t c = 0;
  if (b0 < 0x80) {
    ++*i;
    return b0;
  } else if ((b0 & 0xE0) == 0xC0) {
    length = 2;
    c = b0 & 0x1F;
  } else if ((b0 & 0xF0) == 0xE0) {
    length = 3;
    c = b0 & 0x0F;
  } else if ((b0 & 0xF8) == 0xF0) {
    length = 4;
    c = b0 & 0x07;
  } else {
    return std::nullopt;
  }
  if (*i + static_cast<size_t>(length) > s.size()) return std::nullopt;
  for (int k = 1; k < length; ++k) {
    const unsigned char b = byte(*i + static_cast<size_t>(k));
    if ((b & 0xC0) != 0x80) return std::nullopt;
    c = (c << 6) | (b & 0x3F);
  }
  static constexpr uint32_t kLeast[5] = {0, 0, 0x80, 0x800, 0x10000};
  if (c < kLeast[length] || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return std::nullopt;
  *i += static_cast<size_t>(length);
  return c;
}

// Why a code point may not appear in display text, or nullptr.
const char* Unseen(uint32_t c) {
  if (c < 0x20 || c == 0x7F || (c >= 0x80 && c < 0xA0)) return "a control character";
  if (c == 0x2028 || c == 0x2029) return "a line or paragraph separator";
  if ((c >= 0x202A && c <= 0x202E) || (c >= 0x2066 && c <= 0x2069) || c == 0x200E || c == 0x200F ||
      c == 0x061C) {
    return "a bidirectional control";
  }
  if (c == 0x00AD || c == 0x034F || (c >= 0x200B && c <= 0x200D) || c == 0x2060 ||
      (c >= 0x2061 && c <= 0x2064) || c == 0xFEFF || c == 0x180E || c == 0x115F || c == 0x1160 ||
      c == 0x3164 || c == 0xFFA0 || (c >= 0x17B4 && c <= 0x17B5)) {
    return "an invisible character";
  }
  if ((c >= 0xFE00 && c <= 0xFE0F) || (c >= 0xE0100 && c <= 0xE01EF)) {
    return "a variation selector";
  }
  if (c >= 0xE0000 && c <= 0xE007F) return "a tag character";
  if ((c >= 0xFDD0 && c <= 0xFDEF) || (c & 0xFFFE) == 0xFFFE) return "a noncharacter";
  if (c >= 0xFFF9 && c <= 0xFFFB) return "an interlinear annotation control";
  return nullptr;
}

}  // namespace

Status CheckDisplayText(std::string_view field, std::string_view text, size_t min_chars,
                        size_t max_chars) {
  const std::string name(field);
  size_t chars = 0;
  for (size_t i = 0; i < text.size();) {
    const size_t at = i;
    const std::optional<uint32_t> c = NextCodePoint(text, &i);
    if (!c) return InvalidInput(name + ": not valid UTF-8 at byte " + std::to_string(at));
    ++chars;
    if (const char* why = Unseen(*c)) {
      return InvalidInput(name + ": character " + std::to_string(chars) + " (" + Code(*c) +
                          ") is " + why);
    }
    if (chars > max_chars) {
      return InvalidInput(name + ": longer than " + std::to_string(max_chars) + " characters");
    }
  }
  if (chars < min_chars) {
    return InvalidInput(name + (min_chars == 1
                                    ? ": required"
                                    : ": at least " + std::to_string(min_chars) + " characters"));
  }
  if (!text.empty() && (text.front() == ' ' || text.back() == ' ')) {
    return InvalidInput(name + ": leading or trailing space");
  }
  return Status::Ok();
}

Status CheckName(std::string_view field, std::string_view text, size_t max_chars) {
  const std::string name(field);
  if (text.empty()) return InvalidInput(name + ": required");
  if (text.size() > max_chars) {
    return InvalidInput(name + ": longer than " + std::to_string(max_chars) + " characters");
  }
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c > 0x7E) {
      return InvalidInput(name + ": character " + std::to_string(i + 1) + " (byte 0x" +
                          Code(c).substr(4) +
                          ") is not printable ASCII: names are letters, digits, punctuation and "
                          "single spaces");
    }
    if (c == ' ' && (i == 0 || i + 1 == text.size() || text[i + 1] == ' ')) {
      return InvalidInput(name + ": leading, trailing or double space");
    }
  }
  return Status::Ok();
}

}  // namespace vgm
