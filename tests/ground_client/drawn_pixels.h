// Where a colour was drawn in a rendered image, found from its pixels (not from the drawing
// code's own numbers): the review tests' check that what a person sees is where it should be.
#pragma once

#include <QColor>
#include <QImage>
#include <QPointF>
#include <cstdlib>
#include <optional>

namespace vgm::review::testing {

// The centroid of the pixels within `tolerance` (sum of channel differences) of `color`, in
// image coordinates (a pixel's centre is at +0.5), and how many there are. An ellipse and a dot
// are symmetric about their centre, so the centroid is the centre.
struct Drawn {
  QPointF centre;
  int pixels = 0;
};
inline Drawn FindColour(const QImage& image, const QColor& color, int tolerance = 40) {
  double sx = 0, sy = 0;
  int n = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const QColor c = image.pixelColor(x, y);
      if (std::abs(c.red() - color.red()) + std::abs(c.green() - color.green()) +
              std::abs(c.blue() - color.blue()) <
          tolerance) {
        sx += x + 0.5;
        sy += y + 0.5;
        ++n;
      }
    }
  }
  return {n ? QPointF(sx / n, sy / n) : QPointF(), n};
}

}  // namespace vgm::review::testing
