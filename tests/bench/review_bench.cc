// The review client's cost of opening a stereo pair: PNG decode, the 12-bit contrast stretch,
// and drawing both panels with every overlay, on the long5 testbed's 1024x1024 cameras with a
// 16-bit rendering; and the same with both images fetched from a real vgm-groundd over
// loopback gRPC (FetchImage's 1 MiB chunks, reassembled and checked as the app does).
#include <benchmark/benchmark.h>

#include <QGuiApplication>
#include <cstdlib>

#include <filesystem>
#include <thread>

#include "imaging_fixtures.h"
#include "support/ground_harness.h"
#include "vgm/review/ground_api.h"
#include "vgm/storage/ground_store.h"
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

// Decodes, stretches and draws both images with the overlays, as the window opens a pair.
void DrawPair(const Pair& pair, const review::ImageCache::Entry& left,
              const review::ImageCache::Entry& right, QImage* canvas);

void OpenPair(const Pair& pair, const std::string& left_png, const std::string& right_png,
              QImage* canvas) {
  review::ImageCache::Entry images[2];
  for (int k = 0; k < 2; ++k) {
    const std::string& png = k == 0 ? left_png : right_png;
    QImage raw;
    raw.loadFromData(reinterpret_cast<const uchar*>(png.data()), static_cast<int>(png.size()),
                     "PNG");
    images[k] = {raw, review::StretchForDisplay(raw)};
  }
  DrawPair(pair, images[0], images[1], canvas);
}

// Draws both stretched images with the overlays.
void DrawPair(const Pair& pair, const review::ImageCache::Entry& left,
              const review::ImageCache::Entry& right, QImage* canvas) {
  static const std::vector<QPointF> curve = [] {
    std::vector<QPointF> c;
    for (int i = 0; i < 200; ++i) c.emplace_back(300 + i, 512 + 0.01 * i * i);
    return c;
  }();
  review::ReviewData data = pair.data;
  review::StereoPair stereo;
  stereo.left = left;
  stereo.right = right;
  data.pair = stereo;
  QPainter painter(canvas);
  for (int k = 0; k < 2; ++k) {
    const QImage& display = k == 0 ? data.pair->left.display : data.pair->right.display;
    review::PanelOverlay overlay = review::OverlayFor(data, k == 1);
    if (k == 1) overlay.curve = curve;
    review::DrawPanel(painter, QRectF(0, 0, 1000, 1000), display,
                      review::ViewTransform::Fit(display.size(), QSizeF(1000, 1000)), overlay);
  }
  painter.end();
  benchmark::DoNotOptimize(canvas->bits());
}

void BM_OpenPairWithOverlays(benchmark::State& state) {
  const Pair& pair = LongPair();
  QImage canvas(1000, 1000, QImage::Format_RGB32);
  for (auto _ : state) OpenPair(pair, pair.left_png, pair.right_png, &canvas);
  state.SetLabel("2 x 1024x1024 16-bit PNG: decode, stretch, draw with 7 proposals");
}
BENCHMARK(BM_OpenPairWithOverlays)->Unit(benchmark::kMillisecond)->UseRealTime();

// A real vgm-groundd (long5's nominal models, no rover: out of contact) whose database holds
// the pair as a downlink would have stored it.
class PairServer {
 public:
  PairServer() : dir_(std::filesystem::temp_directory_path() /
                      ("vgm_review_bench_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    const Pair& pair = LongPair();
    {
      auto store = GroundStore::Open((dir_ / "ground.db").string());
      VGM_CHECK(store.ok());
      DownlinkBatch batch;
      batch.cursor = 2;
      for (const char* camera : {"left", "right"}) {
        GroundImage image;
        image.plan_sequence = kPlan;
        image.camera = camera;
        image.cursor = batch.images.size() + 1;
        image.png = camera == std::string("left") ? pair.left_png : pair.right_png;
        image.sha256 = Sha256Hex(image.png);
        batch.images.push_back(image);
      }
      VGM_CHECK((*store)->downlink().StoreDownlink(batch).ok());
    }
    ground_ = std::make_unique<testing::GroundHarness>(dir_, GenerateKeyPair());
    ground_->WriteGrid({0.9, 1.0}, {-0.1, 0.1}, {0.0, 0.1});
    nlohmann::json config = ground_->Config("127.0.0.1:9");
    config["nominal"] = std::string(VGM_SOURCE_DIR) + "/data/long5";
    const std::string error = ground_->Start(config);
    if (!error.empty()) std::fprintf(stderr, "review_bench: %s\n", error.c_str());
    VGM_CHECK(error.empty());
    // Let it detect the fiducial in both (its own work is not the client's).
    for (int i = 0; i < 200 && ground_->Sync().images() < 2; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::this_thread::sleep_for(std::chrono::seconds(2));
    api_ = std::make_unique<review::GroundApi>(
        ground_->address(), testing::GroundUsers().at("val").second, 20000);
  }
  ~PairServer() {
    ground_.reset();
    std::filesystem::remove_all(dir_);
  }
  review::GroundApi& api() { return *api_; }
  static constexpr uint64_t kPlan = 7;

 private:
  std::filesystem::path dir_;
  std::unique_ptr<testing::GroundHarness> ground_;
  std::unique_ptr<review::GroundApi> api_;
};

PairServer& TheServer() {
  static PairServer server;  // one for the process, stopped at its exit
  return server;
}

void BM_FetchAndOpenPairWithOverlays(benchmark::State& state) {
  PairServer& server = TheServer();
  const Pair& pair = LongPair();
  QImage canvas(1000, 1000, QImage::Format_RGB32);
  review::ImageCache no_cache(0);  // every iteration fetches
  for (auto _ : state) {
    // As the window loads a pair (fetched, decoded and stretched at once), then drawn.
    auto images = review::LoadImages(server.api(), no_cache, PairServer::kPlan, 0);
    if (!images.ok()) {
      state.SkipWithError("FetchImage failed");
      break;
    }
    DrawPair(pair, images.value.first, images.value.second, &canvas);
  }
  state.SetLabel("2 x 1024x1024 16-bit PNG fetched from vgm-groundd over loopback gRPC, "
                 "decoded, stretched, drawn with 7 proposals");
}
BENCHMARK(BM_FetchAndOpenPairWithOverlays)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FetchPair(benchmark::State& state) {
  PairServer& server = TheServer();
  size_t bytes = 0;
  for (auto _ : state) {
    auto left = server.api().FetchImage(PairServer::kPlan, 0, "left");
    auto right = server.api().FetchImage(PairServer::kPlan, 0, "right");
    if (!left.ok() || !right.ok()) {
      state.SkipWithError("FetchImage failed");
      break;
    }
    bytes = left.value.size() + right.value.size();
  }
  state.SetLabel("both PNGs from vgm-groundd, " + std::to_string(bytes >> 10) + " KiB");
}
BENCHMARK(BM_FetchPair)->Unit(benchmark::kMillisecond)->UseRealTime();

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
