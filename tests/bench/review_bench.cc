// The review client's cost of opening a stereo pair: PNG decode, the 12-bit contrast stretch,
// and drawing both panels with every overlay, on the long5 testbed's 1024x1024 cameras with a
// 16-bit rendering. (The network fetch is the ground bench's.)
#include <benchmark/benchmark.h>

#include <QGuiApplication>
#include <cstdlib>

#include "imaging_fixtures.h"
#include "vgm/imaging/render.h"
#include "vgm/io/dataset.h"
#include "vgm/review/render.h"

namespace vgm {
namespace {

struct Pair {
  std::string left_png, right_png;
  review::ReviewData data;
};

const Pair& LongPair() {
  static const Pair pair = [] {
    const NominalSystem s = *ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/long5");
    const Eigen::Vector3d c = 0.5 * (s.left.c + s.right.c);
    const Eigen::Vector3d p = c + 1.0 * (s.left.a + s.right.a).normalized();
    const Eigen::Isometry3d X_RoverPlate = testing::PlateFacing(p, c - p, 0.3);
    RenderOptions o;
    o.bit_depth = 16;
    Pair out;
    out.left_png = EncodePng(RenderFiducial(s.left, X_RoverPlate, o)->image);
    o.seed = 2;
    out.right_png = EncodePng(RenderFiducial(s.right, X_RoverPlate, o)->image);
    v1::Target t;
    t.set_name("rock");
    t.mutable_left()->set_u(512);
    t.mutable_left()->set_v(512);
    t.mutable_right()->set_u(400);
    t.mutable_right()->set_v(512);
    out.data.target = t;
    for (const char* name : {"flight", "hips", "epec", "dhtune", "epec-interp", "joint", "auto"}) {
      v1::Proposal pr;
      pr.set_algorithm(name);
      for (auto* image : {pr.mutable_predicted()->mutable_left(),
                          pr.mutable_predicted()->mutable_right()}) {
        image->mutable_pixel()->set_u(510);
        image->mutable_pixel()->set_v(514);
        image->mutable_covariance_px2()->set_uu(2.0);
        image->mutable_covariance_px2()->set_uv(0.4);
        image->mutable_covariance_px2()->set_vv(1.0);
      }
      out.data.proposals.push_back(pr);
    }
    return out;
  }();
  return pair;
}

void BM_OpenPairWithOverlays(benchmark::State& state) {
  const Pair& pair = LongPair();
  QImage canvas(1000, 1000, QImage::Format_RGB32);
  std::vector<QPointF> curve;
  for (int i = 0; i < 200; ++i) curve.emplace_back(300 + i, 512 + 0.01 * i * i);
  for (auto _ : state) {
    review::ReviewData data = pair.data;
    review::StereoPair stereo;
    for (int k = 0; k < 2; ++k) {
      const std::string& png = k == 0 ? pair.left_png : pair.right_png;
      QImage raw;
      raw.loadFromData(reinterpret_cast<const uchar*>(png.data()), static_cast<int>(png.size()),
                       "PNG");
      (k == 0 ? stereo.left : stereo.right) = {raw, review::StretchForDisplay(raw)};
    }
    data.pair = stereo;
    QPainter painter(&canvas);
    for (int k = 0; k < 2; ++k) {
      const QImage& display = k == 0 ? data.pair->left.display : data.pair->right.display;
      review::PanelOverlay overlay = review::OverlayFor(data, k == 1);
      if (k == 1) overlay.curve = curve;
      review::DrawPanel(painter, QRectF(0, 0, 1000, 1000), display,
                        review::ViewTransform::Fit(display.size(), QSizeF(1000, 1000)), overlay);
    }
    painter.end();
    benchmark::DoNotOptimize(canvas.bits());
  }
  state.SetLabel("2 x 1024x1024 16-bit PNG: decode, stretch, draw with 7 proposals");
}
BENCHMARK(BM_OpenPairWithOverlays)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StretchForDisplay(benchmark::State& state) {
  const Pair& pair = LongPair();
  QImage raw;
  raw.loadFromData(reinterpret_cast<const uchar*>(pair.left_png.data()),
                   static_cast<int>(pair.left_png.size()), "PNG");
  for (auto _ : state) benchmark::DoNotOptimize(review::StretchForDisplay(raw).bits());
}
BENCHMARK(BM_StretchForDisplay)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vgm

int main(int argc, char** argv) {
  if (std::getenv("QT_QPA_PLATFORM") == nullptr) setenv("QT_QPA_PLATFORM", "offscreen", 1);
  QGuiApplication app(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
