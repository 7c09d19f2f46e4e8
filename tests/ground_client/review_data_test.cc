#include "vgm/review/review_data.h"

#include <gtest/gtest.h>

namespace vgm::review {
namespace {

QImage Ramp16(int width, int height, int lo, int hi) {
  QImage image(width, height, QImage::Format_Grayscale16);
  for (int y = 0; y < height; ++y) {
    auto* row = reinterpret_cast<quint16*>(image.scanLine(y));
    for (int x = 0; x < width; ++x) {
      row[x] = static_cast<quint16>(lo + (hi - lo) * x / (width - 1));
    }
  }
  return image;
}

TEST(StretchForDisplay, SpreadsTwelveBitDataOverTheDisplayRange) {
  // 12-bit values in a 16-bit PNG: shown raw they would be at most 1/16 of white.
  const QImage display = StretchForDisplay(Ramp16(400, 10, 100, 4000));
  ASSERT_EQ(display.format(), QImage::Format_Grayscale8);
  EXPECT_EQ(display.pixelColor(0, 0).red(), 0);
  EXPECT_EQ(display.pixelColor(399, 0).red(), 255);
  const int mid = display.pixelColor(200, 0).red();
  EXPECT_NEAR(mid, 128, 3);
  // Monotonic: the ramp stays a ramp.
  for (int x = 1; x < 400; ++x) {
    EXPECT_GE(display.pixelColor(x, 5).red(), display.pixelColor(x - 1, 5).red());
  }
}

TEST(StretchForDisplay, KeepsAFlatImageFlat) {
  QImage flat(50, 50, QImage::Format_Grayscale8);
  flat.fill(QColor(90, 90, 90));
  const QImage display = StretchForDisplay(flat);
  EXPECT_EQ(display.pixelColor(10, 10), display.pixelColor(40, 40));
}

TEST(ImageCache, NeverHoldsMoreThanItsCapacity) {
  const QImage one = Ramp16(256, 256, 0, 4095);  // 128 KiB raw
  ImageCache cache(1 << 20);
  for (int i = 0; i < 500; ++i) {
    cache.Insert({static_cast<uint64_t>(i), 0, "left"}, {one, StretchForDisplay(one)});
    ASSERT_LE(cache.bytes(), size_t{1} << 20) << i;
  }
  EXPECT_GE(cache.size(), 3u);
  // The newest are kept, the oldest gone; a hit makes an entry recent again.
  EXPECT_TRUE(cache.Find({499, 0, "left"}).has_value());
  EXPECT_FALSE(cache.Find({0, 0, "left"}).has_value());
  const size_t n = cache.size();
  EXPECT_TRUE(cache.Find({static_cast<uint64_t>(500 - n), 0, "left"}).has_value());
  cache.Insert({1000, 0, "left"}, {one, StretchForDisplay(one)});
  EXPECT_TRUE(cache.Find({static_cast<uint64_t>(500 - n), 0, "left"}).has_value());
  EXPECT_FALSE(cache.Find({static_cast<uint64_t>(501 - n), 0, "left"}).has_value());
}

TEST(PairsOf, ListsPosesWithBothImagesAcceptedInArrivalOrder) {
  std::vector<v1::ImageInfo> images;
  const auto add = [&](int64_t id, uint64_t plan, int pose, const char* camera, bool ok) {
    v1::ImageInfo i;
    i.set_id(id);
    i.set_plan(plan);
    i.set_pose(pose);
    i.set_camera(camera);
    i.set_ok(ok);
    images.push_back(i);
  };
  add(1, 1, 0, "left", true);
  add(2, 1, 0, "right", true);
  add(3, 1, 1, "left", true);
  add(4, 1, 1, "right", false);  // refused: no pair
  add(5, 2, 0, "right", true);
  add(6, 2, 0, "left", true);
  const auto pairs = PairsOf(images);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<uint64_t, int>{1, 0}));
  EXPECT_EQ(pairs[1], (std::pair<uint64_t, int>{2, 0}));
}

}  // namespace
}  // namespace vgm::review
