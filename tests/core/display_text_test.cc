#include "vgm/common/display_text.h"

#include <gtest/gtest.h>

namespace vgm {
namespace {

TEST(CheckName, AcceptsNamesPeopleGiveRocks) {
  for (const char* name : {"rock 1", "Adirondack", "Humphrey_2", "target #3 (sol 41)", "a-b.c:d"}) {
    EXPECT_TRUE(CheckName("name", name, 64).ok()) << name;
  }
}

TEST(CheckName, RefusesNamesThatPrintLikeAnother) {
  const struct {
    std::string name;
    std::string message;
  } cases[] = {
      {std::string("rock 1\0 decoy", 13), "name: character 7 (byte 0x00) is not printable ASCII"},
      {"rock 1\xe2\x80\x8b", "name: character 7 (byte 0xE2) is not printable ASCII"},  // ZWSP
      {"r\xd0\xbe"
       "ck 1",
       "name: character 2 (byte 0xD0) is not printable ASCII"},  // Cyrillic o
      {"rock\xc2\xa0"
       "1",
       "name: character 5 (byte 0xC2) is not printable ASCII"},  // NBSP
      {"rock\n1", "name: character 5 (byte 0x0A) is not printable ASCII"},
      {"\x1b[31mrock", "name: character 1 (byte 0x1B) is not printable ASCII"},
      {"rock  1", "name: leading, trailing or double space"},
      {" rock", "name: leading, trailing or double space"},
      {"rock ", "name: leading, trailing or double space"},
      {"", "name: required"},
      {std::string(65, 'x'), "name: longer than 64 characters"},
  };
  for (const auto& c : cases) {
    const Status status = CheckName("name", c.name, 64);
    ASSERT_FALSE(status.ok()) << c.name;
    EXPECT_EQ(status.message().substr(0, c.message.size()), c.message) << c.name;
  }
}

TEST(CheckDisplayText, AcceptsFreeTextInAnyScript) {
  for (const char* text : {"lowest predicted residual", "Überprüft: Ziel erreichbar",
                           "решено на планёрке", "計画どおり", "α ≈ 0.3 mm, ok"}) {
    EXPECT_TRUE(CheckDisplayText("reason", text, 1, 500).ok()) << text;
  }
}

TEST(CheckDisplayText, RefusesWhatCannotBeSeenOrSteersTheTerminal) {
  const struct {
    std::string text;
    std::string message;
  } cases[] = {
      {std::string("a\0b", 3), "reason: character 2 (U+0000) is a control character"},
      {"a\tb", "reason: character 2 (U+0009) is a control character"},
      {"a\x7f", "reason: character 2 (U+007F) is a control character"},
      {"a\xc2\x85", "reason: character 2 (U+0085) is a control character"},
      {"ok\xe2\x80\x8b", "reason: character 3 (U+200B) is an invisible character"},
      {"ok\xef\xbb\xbf", "reason: character 3 (U+FEFF) is an invisible character"},
      {"ok\xe2\x80\xae"
       "desrever",
       "reason: character 3 (U+202E) is a bidirectional control"},
      {"ok\xe2\x81\xa6", "reason: character 3 (U+2066) is a bidirectional control"},
      {"ok\xe2\x80\xa8", "reason: character 3 (U+2028) is a line or paragraph separator"},
      {"ok\xf3\xa0\x80\x81", "reason: character 3 (U+E0001) is a tag character"},
      {"ok\xef\xb8\x8f", "reason: character 3 (U+FE0F) is a variation selector"},
      {"\xff", "reason: not valid UTF-8 at byte 0"},
      {"a\xc0\xaf", "reason: not valid UTF-8 at byte 1"},      // overlong '/'
      {"a\xed\xa0\x80", "reason: not valid UTF-8 at byte 1"},  // a surrogate
      {"a\xe2\x82", "reason: not valid UTF-8 at byte 1"},      // cut short
      {"", "reason: required"},
      {" padded", "reason: leading or trailing space"},
      {std::string(501, 'x'), "reason: longer than 500 characters"},
  };
  for (const auto& c : cases) {
    const Status status = CheckDisplayText("reason", c.text, 1, 500);
    ASSERT_FALSE(status.ok()) << c.text;
    EXPECT_EQ(status.message(), c.message);
  }
  // The limit counts characters, not bytes.
  std::string cyrillic;
  for (int i = 0; i < 500; ++i) cyrillic += "ж";
  EXPECT_TRUE(CheckDisplayText("reason", cyrillic, 1, 500).ok());
}

}  // namespace
}  // namespace vgm
