#include "vgm/review/render.h"

#include <gtest/gtest.h>

#include <QDir>
#include <cmath>
#include <cstdlib>
#include <set>

#include "drawn_pixels.h"

namespace vgm::review {
namespace {

// Where a colour was drawn on the panel, in image pixels.
std::optional<QPointF> DrawnCentre(const QImage& panel, const QColor& color,
                                   const ViewTransform& view) {
  const testing::Drawn drawn = testing::FindColour(panel, color);
  if (drawn.pixels < 5) return std::nullopt;
  return view.ToImage(drawn.centre);
}

TEST(ViewTransform, MapsPixelCentresAndBack) {
  const ViewTransform view = ViewTransform::Fit(QSize(640, 480), QSizeF(1280, 1000));
  EXPECT_DOUBLE_EQ(view.zoom, 2.0);
  // The top-left pixel's outer corner is the image's corner on the panel.
  const QPointF corner = view.ToPanel({-0.5, -0.5});
  EXPECT_NEAR(corner.x(), 0, 1e-9);
  EXPECT_NEAR(corner.y(), 20, 1e-9);
  const QPointF uv(123.25, 45.75);
  const QPointF back = view.ToImage(view.ToPanel(uv));
  EXPECT_NEAR(back.x(), uv.x(), 1e-12);
  EXPECT_NEAR(back.y(), uv.y(), 1e-12);
  const ViewTransform zoomed = view.ZoomedAbout(QPointF(300, 200), 3);
  const QPointF anchor = zoomed.ToImage(QPointF(300, 200));
  const QPointF before = view.ToImage(QPointF(300, 200));
  EXPECT_NEAR(anchor.x(), before.x(), 1e-9);
  EXPECT_NEAR(anchor.y(), before.y(), 1e-9);
}

TEST(DrawPanel, DrawsAMarkerWhereItsPixelIs) {
  QImage black(200, 150, QImage::Format_Grayscale8);
  black.fill(Qt::black);
  for (const QPointF uv : {QPointF(40.3, 70.8), QPointF(151.5, 20.25), QPointF(0, 0)}) {
    ViewTransform view;
    view.zoom = 3.7;
    view.origin = QPointF(uv.x() - 30, uv.y() - 20);
    QImage panel(240, 160, QImage::Format_RGB32);
    QPainter painter(&panel);
    PanelOverlay overlay;
    overlay.labels = false;
    Eigen::Matrix2d c;
    c << 4, 1.5, 1.5, 2;
    overlay.markers.push_back({uv, QColor(60, 110, 255), Marker::Shape::kDot, "", c});
    DrawPanel(painter, QRectF(0, 0, 240, 160), black, view, overlay);
    painter.end();
    const auto centre = DrawnCentre(panel, QColor(60, 110, 255), view);
    ASSERT_TRUE(centre.has_value());
    EXPECT_LT(QLineF(*centre, uv).length(), 0.1) << uv.x() << "," << uv.y();
  }
}

// A deterministic review: a textured 16-bit pair, a target, proposals with ellipses, plans.
ReviewData SyntheticReview() {
  ReviewData d;
  d.status.set_rover_sol(4);
  d.status.set_images(12);
  d.status.set_samples(6);
  const auto add_model = [&](const char* name, double before, double after) {
    v1::Model* m = d.status.add_models();
    m->set_algorithm(name);
    m->set_residual_before(before);
    m->set_residual_after(after);
    m->set_residual_unit("px");
  };
  add_model("hips", 3.1, 0.21);
  add_model("dhtune", 3.1, 0.35);
  QImage raw(320, 240, QImage::Format_Grayscale16);
  for (int y = 0; y < raw.height(); ++y) {
    auto* row = reinterpret_cast<quint16*>(raw.scanLine(y));
    for (int x = 0; x < raw.width(); ++x) {
      const bool check = ((x - 150) >= 0) == ((y - 110) >= 0);
      row[x] = static_cast<quint16>(std::abs(x - 150) < 12 && std::abs(y - 110) < 12
                                        ? (check ? 3800 : 300)
                                        : 1500 + 600 * std::sin(x * 0.05) * std::cos(y * 0.07));
    }
  }
  StereoPair pair;
  pair.plan = 3;
  pair.pose = 0;
  pair.sol = 3;
  pair.left = pair.right = {raw, StretchForDisplay(raw)};
  d.pair = pair;
  v1::Target t;
  t.set_id(7);
  t.set_name("rock 7");
  t.set_designated_by("sam");
  t.mutable_left()->set_u(149.5);
  t.mutable_left()->set_v(109.5);
  t.mutable_right()->set_u(149.5);
  t.mutable_right()->set_v(109.5);
  for (double x : {0.84, -0.13, 0.04}) t.add_p_rover(x);
  d.target = t;
  d.targets.push_back(t);
  const auto add_proposal = [&](const char* name, int64_t id, double mm, double du, double s) {
    v1::Proposal p;
    p.set_id(id);
    p.set_target_id(7);
    p.set_algorithm(name);
    p.set_status("open");
    p.set_predicted_residual_mm(mm);
    for (double q : {-0.2, 1.85, -1.9, 0.83, 1.5}) p.add_q_rad(q);
    for (v1::ImagePrediction* image :
         {p.mutable_predicted()->mutable_left(), p.mutable_predicted()->mutable_right()}) {
      image->mutable_pixel()->set_u(149.5 + du);
      image->mutable_pixel()->set_v(109.5 - du);
      image->mutable_covariance_px2()->set_uu(s * s);
      image->mutable_covariance_px2()->set_uv(0.3 * s * s);
      image->mutable_covariance_px2()->set_vv(0.5 * s * s);
    }
    d.proposals.push_back(p);
  };
  add_proposal("dhtune", 11, 0.31, 0.4, 1.5);
  add_proposal("hips", 12, 0.42, -0.6, 2.0);
  v1::Proposal none;
  none.set_id(13);
  none.set_target_id(7);
  none.set_algorithm("flight");
  none.set_status("open");
  none.set_note("out of reach: 0.12 m beyond the arm's workspace");
  d.proposals.push_back(none);
  for (int sol = 2; sol <= 4; ++sol) {
    v1::Plan p;
    p.set_sol(sol);
    p.set_sequence(static_cast<uint64_t>(sol));
    p.set_plan_id("sol" + std::to_string(sol) + "-move-" + std::to_string(sol));
    p.set_kind("move");
    p.set_target_id(7);
    p.set_algorithm(sol == 3 ? "hips" : "dhtune");
    p.set_state(sol == 4 ? "pending" : "executed");
    p.set_approved_by("pat");
    p.set_reason("lowest predicted residual");
    p.set_predicted_residual_mm(0.3 + 0.05 * sol);
    p.set_achieved_mm(sol == 4 ? -1 : 0.25 + 0.1 * sol);
    p.set_achieved_px(sol == 4 ? -1 : 0.2 + 0.05 * sol);
    p.set_predicted_px(0.25 + 0.04 * sol);
    d.plans.push_back(p);
  }
  return d;
}

TEST(ModelChart, DrawsEachSampleWhereItsResidualIsAndRingsTheDownweighted) {
  v1::GroundStatus status;
  status.set_samples(6);
  v1::ModelResiduals hips;
  hips.mutable_model()->set_algorithm("hips");
  hips.mutable_model()->set_residual_unit("px");
  hips.mutable_model()->set_residual_before(3.0);
  hips.mutable_model()->set_residual_after(0.9);
  for (int k = 0; k < 6; ++k) {
    v1::SampleResidual* r = hips.add_samples();
    r->set_sample_id(k + 1);
    r->set_residual(k == 5 ? 2.0 : 0.1 + 0.05 * k);  // the last sample fits worst, down-weighted
    r->set_downweighted(k == 5);
  }
  v1::ModelResiduals flight;  // first, as the server lists it, in the same unit
  flight.mutable_model()->set_algorithm("flight");
  flight.mutable_model()->set_residual_unit("px");
  flight.mutable_model()->set_residual_before(3.0);
  flight.mutable_model()->set_residual_after(3.0);
  for (int k = 0; k < 6; ++k) flight.add_samples()->set_residual(3.0);
  QImage chart(900, 300, QImage::Format_RGB32);
  chart.fill(Qt::white);
  {
    QPainter painter(&chart);
    DrawModelChart(painter, QRectF(0, 0, chart.width(), chart.height()), status, {flight, hips});
  }
  if (const char* dir = std::getenv("VGM_SCREENSHOT_DIR"))
    chart.save(QString(dir) + "/model_chart.png");
  const auto [dots, dot_pixels] = testing::FindColour(chart, AlgorithmColor("hips"));
  const auto [ring, ring_pixels] = testing::FindColour(chart, kDownweightedColor);
  ASSERT_GT(dot_pixels, 20);
  ASSERT_GT(ring_pixels, 10) << "the down-weighted sample has no ring";
  // The ring is on the last sample (right of the dots' mean) and the worst (above it).
  EXPECT_GT(ring.x(), dots.x() + 100);
  EXPECT_LT(ring.y(), dots.y() - 5);
}

TEST(Sheet, MatchesTheGoldenImage) {
  QImage sheet(1754, 1240, QImage::Format_RGB32);
  {
    QPainter painter(&sheet);
    DrawSheet(painter, QRectF(0, 0, sheet.width(), sheet.height()), SyntheticReview());
  }
  // Not blank: ink, the images' greys and the algorithms' colours.
  int64_t ink = 0;
  std::set<QRgb> colors;
  for (int y = 0; y < sheet.height(); y += 2) {
    for (int x = 0; x < sheet.width(); x += 2) {
      const QRgb c = sheet.pixel(x, y);
      if (c != qRgb(255, 255, 255)) ++ink;
      colors.insert(c);
    }
  }
  EXPECT_GT(ink, int64_t{sheet.width()} * sheet.height() / 4 / 5);
  EXPECT_GT(colors.size(), 200u);

  const QString golden = QString(VGM_SOURCE_DIR) + "/tests/ground_client/golden/sheet.png";
  if (std::getenv("VGM_UPDATE_GOLDEN") != nullptr) {
    QDir().mkpath(QString(VGM_SOURCE_DIR) + "/tests/ground_client/golden");
    ASSERT_TRUE(sheet.save(golden, "PNG"));
    GTEST_SKIP() << "wrote " << golden.toStdString();
  }
  const QImage expected = QImage(golden).convertToFormat(QImage::Format_RGB32);
  ASSERT_FALSE(expected.isNull()) << "no golden image " << golden.toStdString()
                                  << " (VGM_UPDATE_GOLDEN=1 writes it)";
  ASSERT_EQ(expected.size(), sheet.size());
  // Tolerance for font rasterisation: per 8x8 block, the mean grey may differ by 6 levels.
  int bad_blocks = 0, blocks = 0;
  for (int by = 0; by + 8 <= sheet.height(); by += 8) {
    for (int bx = 0; bx + 8 <= sheet.width(); bx += 8) {
      double a = 0, b = 0;
      for (int y = by; y < by + 8; ++y) {
        for (int x = bx; x < bx + 8; ++x) {
          a += qGray(sheet.pixel(x, y));
          b += qGray(expected.pixel(x, y));
        }
      }
      ++blocks;
      if (std::abs(a - b) / 64 > 6) ++bad_blocks;
    }
  }
  EXPECT_LT(bad_blocks, blocks / 200) << bad_blocks << " of " << blocks << " blocks differ";
}

}  // namespace
}  // namespace vgm::review
