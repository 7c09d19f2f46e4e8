// vgm-review's window driven by QTest against the real processes: vgm-testbed, vgm-roverd and
// vgm-groundd on loopback, after one calibration sweep. Screenshots of each view go to
// $VGM_SCREENSHOT_DIR when it is set (docs/review.md shows them).
#include <gtest/gtest.h>

#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPushButton>
#include <QSpinBox>
#include <QTest>
#include <thread>

#include "drawn_pixels.h"
#include "support/ground_harness.h"
#include "support/proc_stats.h"
#include "support/rover_harness.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"
#include "vgm/review/main_window.h"

namespace vgm {
namespace {

using testing::GroundHarness;
using testing::RoverHarness;

bool WaitUntil(const std::function<bool()>& done, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

void Screenshot(QWidget* widget, const std::string& name) {
  const char* dir = std::getenv("VGM_SCREENSHOT_DIR");
  if (dir == nullptr) return;
  std::filesystem::create_directories(dir);
  widget->grab().save(QString::fromStdString(std::string(dir) + "/" + name + ".png"));
}

class ReviewWindow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rover_ = new RoverHarness(std::filesystem::path(::testing::TempDir()) /
                              ("vgm_review_" + std::to_string(::getpid())));
    ASSERT_EQ(rover_->StartTestbed({.joint_speed = 4.0, .seed = 5}), "");
    ASSERT_EQ(rover_->StartRoverd(rover_->Config()), "");
    ground_ = new GroundHarness(rover_->dir(), rover_->keys());
    ground_->WriteGrid({0.75, 0.87, 0.99}, {-0.22, -0.10, 0.02}, {-0.05, 0.07, 0.13});
    ASSERT_EQ(ground_->Start(ground_->Config(rover_->rover_address())), "");
    v1::CalibrationRequest calibrate;
    calibrate.set_sol(1);
    calibrate.set_reason("first calibration");
    v1::DecideReply approved;
    ASSERT_TRUE(
        ground_->stub().PlanCalibration(GroundHarness::As("pat").get(), calibrate, &approved).ok());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(4);
    while (std::chrono::steady_clock::now() < deadline) {
      const v1::GroundStatus status = ground_->Sync();
      v1::Timeline timeline;
      (void)ground_->stub().GetTimeline(GroundHarness::As("val").get(), {}, &timeline);
      const bool done = timeline.plans_size() > 0 && timeline.plans(0).state() == "executed";
      if (done && status.samples() >= 20 && status.models_size() > 0 &&
          status.models(0).sample_count() == status.samples()) {
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    FAIL() << "the calibration sweep was not observed\n" << ground_->process().Log();
  }
  static void TearDownTestSuite() {
    delete ground_;
    delete rover_;
  }

  std::unique_ptr<review::MainWindow> Open(const std::string& user) {
    const std::string token = testing::GroundUsers().at(user).second;
    apis_.push_back(std::make_unique<review::GroundApi>(ground_->address(), token, 20000));
    auto window = std::make_unique<review::MainWindow>(apis_.back().get(), &cache_, 0);
    window->resize(1500, 950);
    window->show();
    EXPECT_TRUE(WaitUntil([&] { return window->Idle() && window->data().pair.has_value(); }, 30000))
        << window->message().toStdString();
    return window;
  }
  // Names the pending designation, presses the button and returns the target the server stored
  // under that name (nothing when the window did not say it was designated).
  static std::optional<v1::Target> DesignateThroughTheWindow(review::MainWindow* window,
                                                             const std::string& name) {
    window->findChild<QLineEdit*>("target_name")->setText(QString::fromStdString(name));
    QTest::mouseClick(window->findChild<QPushButton*>("designate"), Qt::LeftButton);
    if (!WaitUntil([&] { return window->Idle() && window->message().contains("designated"); },
                   20000)) {
      return std::nullopt;
    }
    v1::TargetList targets;
    if (!ground_->stub().ListTargets(GroundHarness::As("val").get(), {}, &targets).ok()) {
      return std::nullopt;
    }
    for (const v1::Target& t : targets.targets()) {
      if (t.name() == name) return t;
    }
    return std::nullopt;
  }
  // Waits for the window's calls to end.
  static void Settle(review::MainWindow* window) {
    EXPECT_TRUE(WaitUntil([&] { return window->Idle(); }, 60000));
  }

  static RoverHarness* rover_;
  static GroundHarness* ground_;
  std::vector<std::unique_ptr<review::GroundApi>> apis_;
  review::ImageCache cache_{size_t{256} << 20};
};
RoverHarness* ReviewWindow::rover_ = nullptr;
GroundHarness* ReviewWindow::ground_ = nullptr;

TEST_F(ReviewWindow, AClickOnTheLeftImageDesignatesTheClickedPixelWithTheServersMatch) {
  auto window = Open("sam");
  ASSERT_TRUE(window->data().pair);
  const v1::ImageInfo& left_info = window->data().pair->left_info;
  ASSERT_TRUE(left_info.detected()) << "the newest pair's left image shows no fiducial";
  const QPointF fiducial(left_info.fiducial().u(), left_info.fiducial().v());
  // Zoomed in, the fiducial in the middle of the view.
  review::ImageView* left = window->left_view();
  review::ViewTransform view;
  view.zoom = 2.7;
  view.origin = fiducial - QPointF(left->width() / 2.0, left->height() / 2.0) / view.zoom;
  left->SetView(view);
  const QPoint at = left->ToWidget(fiducial).toPoint();
  const QPointF clicked = left->ToImage(QPointF(at));
  QTest::mouseClick(left, Qt::LeftButton, Qt::NoModifier, at);
  ASSERT_TRUE(WaitUntil([&] { return window->Idle() && window->match().has_value(); }, 20000))
      << window->message().toStdString();
  ASSERT_TRUE(window->match()->matched()) << window->match()->refusal();
  Screenshot(window.get(), "designate");
  const std::optional<v1::Target> stored = DesignateThroughTheWindow(window.get(), "clicked plate");
  ASSERT_TRUE(stored.has_value()) << window->message().toStdString();
  const v1::Target* target = &*stored;
  // The clicked point, through the zoom: to rounding, and within half a pixel of the plate.
  EXPECT_NEAR(target->left().u(), clicked.x(), 1e-9);
  EXPECT_NEAR(target->left().v(), clicked.y(), 1e-9);
  EXPECT_LT(QLineF(QPointF(target->left().u(), target->left().v()), fiducial).length(), 0.5);
  // The right pixel is the server's own match of that pixel, asked for independently.
  v1::MatchRequest request;
  request.mutable_left()->set_u(clicked.x());
  request.mutable_left()->set_v(clicked.y());
  request.set_image_plan(window->data().pair->plan);
  request.set_image_pose(window->data().pair->pose);
  v1::StereoMatch match;
  ASSERT_TRUE(ground_->stub().MatchStereo(GroundHarness::As("val").get(), request, &match).ok());
  ASSERT_TRUE(match.matched());
  EXPECT_NEAR(target->right().u(), match.right().u(), 1e-9);
  EXPECT_NEAR(target->right().v(), match.right().v(), 1e-9);
  EXPECT_GT(target->correlation_score(), 0.8);
  EXPECT_GT(match.epipolar_curve_size(), 10);
}

TEST_F(ReviewWindow, DraggingTheRightMarkerDesignatesTheDroppedPixel) {
  auto window = Open("sam");
  const v1::ImageInfo& left_info = window->data().pair->left_info;
  ASSERT_TRUE(left_info.detected());
  review::ImageView* left = window->left_view();
  const QPoint at = left->ToWidget({left_info.fiducial().u(), left_info.fiducial().v()}).toPoint();
  QTest::mouseClick(left, Qt::LeftButton, Qt::NoModifier, at);
  ASSERT_TRUE(WaitUntil([&] { return window->Idle() && window->match().has_value(); }, 20000));
  // The left ring dragged one screen pixel: a new left pixel, matched again.
  QTest::mousePress(left, Qt::LeftButton, Qt::NoModifier, at);
  QTest::mouseMove(left, at + QPoint(1, 0));
  QTest::mouseRelease(left, Qt::LeftButton, Qt::NoModifier, at + QPoint(1, 0));
  ASSERT_TRUE(left->handle().has_value());
  EXPECT_LT(QLineF(*left->handle(), left->ToImage(QPointF(at + QPoint(1, 0)))).length(), 1e-9);
  ASSERT_TRUE(WaitUntil([&] { return window->Idle() && window->match().has_value(); }, 20000));
  review::ImageView* right = window->right_view();
  ASSERT_TRUE(right->handle().has_value());
  // Zoomed in on the match, the ring dragged 20 screen pixels right and 10 down.
  review::ViewTransform view;
  view.zoom = 4;
  view.origin = *right->handle() - QPointF(right->width(), right->height()) / (2 * view.zoom);
  right->SetView(view);
  const QPoint from = right->ToWidget(*right->handle()).toPoint();
  const QPoint to = from + QPoint(20, 10);
  QTest::mousePress(right, Qt::LeftButton, Qt::NoModifier, from);
  QTest::mouseMove(right, from + QPoint(10, 5));
  QTest::mouseMove(right, to);
  QTest::mouseRelease(right, Qt::LeftButton, Qt::NoModifier, to);
  const QPointF dropped = right->ToImage(QPointF(to));
  ASSERT_TRUE(right->handle().has_value());
  EXPECT_LT(QLineF(*right->handle(), dropped).length(), 1e-9);
  const std::optional<v1::Target> stored = DesignateThroughTheWindow(window.get(), "dragged plate");
  ASSERT_TRUE(stored.has_value()) << window->message().toStdString();
  const v1::Target& target = *stored;
  EXPECT_NEAR(target.right().u(), dropped.x(), 1e-9);
  EXPECT_NEAR(target.right().v(), dropped.y(), 1e-9);
  EXPECT_EQ(target.correlation_score(), 0);  // placed by hand, not matched
}

TEST_F(ReviewWindow, ARefusedMatchIsSaidInRedWithTheServersReasonAndLeavesAHandleToDrag) {
  auto window = Open("sam");
  const uint64_t plan = window->data().pair->plan;
  const int pose = window->data().pair->pose;
  // A left pixel the server refuses to match (too little texture, or two peaks) whose epipolar
  // curve crosses the right image, and so do its neighbours a pixel away (the click lands within
  // a pixel of it through the zoom): looked for on a grid across the image, asked of the server.
  const auto refuses = [&](double u, double v) {
    v1::MatchRequest request;
    request.mutable_left()->set_u(u);
    request.mutable_left()->set_v(v);
    request.set_image_plan(plan);
    request.set_image_pose(pose);
    v1::StereoMatch match;
    if (!ground_->stub().MatchStereo(GroundHarness::As("val").get(), request, &match).ok() ||
        match.matched()) {
      return false;
    }
    const QSize size = window->data().pair->right.raw.size();
    for (const v1::Pixel& c : match.epipolar_curve()) {
      if (QRectF(-0.5, -0.5, size.width(), size.height()).contains(QPointF(c.u(), c.v())))
        return true;  // the curve is seen in the right image
    }
    return false;
  };
  std::optional<QPointF> refused;
  const int width = window->data().pair->left.raw.width();
  const int height = window->data().pair->left.raw.height();
  for (int y = height / 4; y < height - 40 && !refused; y += 37) {
    for (int x = width / 4; x < width - 40 && !refused; x += 41) {
      if (refuses(x, y) && refuses(x - 1, y) && refuses(x + 1, y) && refuses(x, y - 1) &&
          refuses(x, y + 1)) {
        refused = QPointF(x, y);
      }
    }
  }
  ASSERT_TRUE(refused.has_value()) << "every grid pixel of the pair matched";
  review::ImageView* left = window->left_view();
  review::ViewTransform view;
  view.zoom = 1.5;
  view.origin = *refused - QPointF(left->width() / 2.0, left->height() / 2.0) / view.zoom;
  left->SetView(view);
  const QPoint at = left->ToWidget(*refused).toPoint();
  QTest::mouseClick(left, Qt::LeftButton, Qt::NoModifier, at);
  ASSERT_TRUE(WaitUntil([&] { return window->Idle() && window->match().has_value(); }, 20000));
  ASSERT_FALSE(window->match()->matched());
  const QLabel* label = window->findChild<QLabel*>("match_label");
  ASSERT_NE(label, nullptr);
  EXPECT_TRUE(label->text().startsWith(QString::fromStdString(window->match()->refusal())))
      << label->text().toStdString();
  EXPECT_TRUE(label->text().contains("drag the right marker")) << label->text().toStdString();
  EXPECT_TRUE(label->styleSheet().contains("#b00020")) << "not said in red";
  EXPECT_FALSE(window->match()->refusal().empty());
  // A handle on the epipolar curve, inside the right image, to drag onto the rock.
  ASSERT_TRUE(window->right_view()->handle().has_value());
  const QPointF handle = *window->right_view()->handle();
  const QSize right_size = window->data().pair->right.raw.size();
  EXPECT_TRUE(QRectF(-0.5, -0.5, right_size.width(), right_size.height()).contains(handle));
  double nearest = 1e9;
  for (const v1::Pixel& p : window->match()->epipolar_curve())
    nearest = std::min(nearest, QLineF(handle, QPointF(p.u(), p.v())).length());
  EXPECT_LT(nearest, 1e-9);
  Screenshot(window.get(), "refused_match");
}

TEST_F(ReviewWindow, AViewerHasNoButtonsToDecideOrDesignate) {
  auto window = Open("val");
  EXPECT_EQ(window->findChild<QPushButton*>("approve"), nullptr);
  EXPECT_EQ(window->findChild<QPushButton*>("reject"), nullptr);
  EXPECT_EQ(window->findChild<QPushButton*>("designate"), nullptr);
  EXPECT_EQ(window->findChild<QPushButton*>("propose"), nullptr);
  auto planner = Open("pat");
  EXPECT_NE(planner->findChild<QPushButton*>("approve"), nullptr);
  EXPECT_EQ(planner->findChild<QPushButton*>("designate"), nullptr);
}

TEST_F(ReviewWindow, AnApprovalThroughTheButtonMakesThePlanAndALostRaceIsShown) {
  const NominalSystem& nominal = rover_->nominal();
  v1::Target rock;
  ASSERT_TRUE(ground_->stub()
                  .Designate(GroundHarness::As("sam").get(),
                             GroundHarness::PixelsOf("rock for review", nominal.left, nominal.right,
                                                     {0.84, -0.13, 0.04}),
                             &rock)
                  .ok());
  const v1::ProposalList proposals = ground_->Propose(rock.id());
  std::vector<int64_t> commanded;
  for (const v1::Proposal& p : proposals.proposals()) {
    if (p.q_rad_size() > 0) commanded.push_back(p.id());
  }
  ASSERT_GE(commanded.size(), 2u);

  auto pat = Open("pat");
  pat->SelectTarget(rock.id());
  Settle(pat.get());
  ASSERT_EQ(pat->data().proposals.size(), static_cast<size_t>(proposals.proposals_size()));
  pat->SelectProposal(commanded[0]);
  pat->findChild<QSpinBox*>("sol")->setValue(2);
  pat->findChild<QLineEdit*>("reason")->setText("review test: lowest predicted");
  Screenshot(pat.get(), "review");
  QTest::mouseClick(pat->findChild<QPushButton*>("approve"), Qt::LeftButton);
  ASSERT_TRUE(WaitUntil([&] { return pat->Idle() && pat->message().contains("approved"); }, 30000))
      << pat->message().toStdString();
  v1::Timeline timeline;
  ASSERT_TRUE(ground_->stub().GetTimeline(GroundHarness::As("val").get(), {}, &timeline).ok());
  const v1::Plan* plan = nullptr;
  for (const v1::Plan& p : timeline.plans()) {
    if (p.sol() == 2) plan = &p;
  }
  ASSERT_NE(plan, nullptr);
  EXPECT_EQ(plan->proposal_id(), commanded[0]);
  EXPECT_EQ(plan->approved_by(), "pat");

  // A second planner, a moment late, approves another proposal for the same sol.
  auto quinn = Open("quinn");
  quinn->SelectTarget(rock.id());
  Settle(quinn.get());
  quinn->SelectProposal(commanded[1]);
  quinn->findChild<QSpinBox*>("sol")->setValue(2);
  quinn->findChild<QLineEdit*>("reason")->setText("review test: too late");
  QTest::mouseClick(quinn->findChild<QPushButton*>("approve"), Qt::LeftButton);
  ASSERT_TRUE(
      WaitUntil([&] { return quinn->Idle() && quinn->message().contains("refused"); }, 30000))
      << quinn->message().toStdString();
  EXPECT_TRUE(quinn->message().contains("sol 2 already has plan"))
      << quinn->message().toStdString();
  Screenshot(quinn.get(), "race_lost");
}

TEST_F(ReviewWindow, EachProposalIsDrawnWhereItsModelProjectsItsPredictedPoint) {
  const NominalSystem& nominal = rover_->nominal();
  v1::Target rock;
  ASSERT_TRUE(ground_->stub()
                  .Designate(GroundHarness::As("sam").get(),
                             GroundHarness::PixelsOf("rock for overlay", nominal.left,
                                                     nominal.right, {0.9, -0.05, 0.0}),
                             &rock)
                  .ok());
  (void)ground_->Propose(rock.id());
  auto window = Open("val");
  window->SelectTarget(rock.id());
  Settle(window.get());
  int checked = 0;
  for (const v1::Proposal& p : window->data().proposals) {
    // EPEC, DHTune and flight keep the nominal cameras: their projection is independent of the
    // client. (HIPS's and joint's are their refit ones.)
    if (!p.has_predicted() || p.algorithm() == "hips" || p.algorithm() == "joint") continue;
    const Eigen::Vector3d p_Rover(p.predicted().p_rover(0), p.predicted().p_rover(1),
                                  p.predicted().p_rover(2));
    for (bool right : {false, true}) {
      const Eigen::Vector2d expected =
          *ProjectToPixel(right ? nominal.right : nominal.left, p_Rover);
      // Only this proposal's overlay, on the real image, zoomed in.
      review::ReviewData one = window->data();
      one.proposals = {p};
      review::PanelOverlay overlay = review::OverlayFor(one, right);
      overlay.labels = false;
      overlay.caption.clear();
      overlay.markers.erase(overlay.markers.begin());  // the target's cross
      review::ViewTransform view;
      view.zoom = 6;
      view.origin = QPointF(expected.x() - 20, expected.y() - 20);
      QImage panel(240, 240, QImage::Format_RGB32);
      QImage black(one.pair->left.display.size(), QImage::Format_Grayscale8);
      black.fill(Qt::black);
      {
        QPainter painter(&panel);
        review::DrawPanel(painter, QRectF(0, 0, 240, 240), black, view, overlay);
      }
      const review::testing::Drawn found =
          review::testing::FindColour(panel, review::AlgorithmColor(p.algorithm()));
      ASSERT_GT(found.pixels, 5) << p.algorithm();
      const QPointF drawn = view.ToImage(found.centre);
      EXPECT_LT(QLineF(drawn, QPointF(expected.x(), expected.y())).length(), 0.5)
          << p.algorithm() << (right ? " right" : " left");
      ++checked;
    }
  }
  EXPECT_GE(checked, 4);
  Screenshot(window.get(), "overlay");
}

TEST_F(ReviewWindow, TheSheetCommandDrawsATargetsPage) {
  v1::TargetList targets;
  ASSERT_TRUE(ground_->stub().ListTargets(GroundHarness::As("val").get(), {}, &targets).ok());
  ASSERT_GT(targets.targets_size(), 0);
  const int64_t id = targets.targets(targets.targets_size() - 1).id();
  for (const char* name : {"sheet.png", "sheet.pdf"}) {
    const std::string out = (rover_->dir() / name).string();
    const std::string log = out + ".log";
    const std::string command = "VGM_TOKEN=token-val-viewer " + std::string(VGM_REVIEW_BINARY) +
                                " --server " + ground_->address() + " --sheet " +
                                std::to_string(id) + " --out " + out + " >" + log + " 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command << "\n" << ReadFile(log).value_or("");
    ASSERT_TRUE(std::filesystem::exists(out));
    EXPECT_GT(std::filesystem::file_size(out), 20000u) << name;
  }
  const QImage sheet((rover_->dir() / "sheet.png").string().c_str());
  ASSERT_EQ(sheet.size(), QSize(1754, 1240));
  if (const char* dir = std::getenv("VGM_SCREENSHOT_DIR")) {
    std::filesystem::create_directories(dir);
    sheet.save(QString(dir) + "/sheet.png");
  }
  // An unknown token is refused with vgm's exit code for it.
  const std::string refused = std::string(VGM_REVIEW_BINARY) + " --server " + ground_->address() +
                              " --token nobody --sheet " + std::to_string(id) + " --out " +
                              (rover_->dir() / "x.png").string() + " >/dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(refused.c_str())), 5);
}

TEST_F(ReviewWindow, MemoryStaysBoundedOverManyPairs) {
  // A small cache, every pair of the sweep three times over: the decoded images beyond the
  // cache's capacity are let go.
  constexpr size_t kCacheBytes = size_t{8} << 20;
  review::ImageCache cache(kCacheBytes);
  review::GroundApi api(ground_->address(), testing::GroundUsers().at("val").second, 20000);
  review::MainWindow window(&api, &cache, 0);
  window.show();
  ASSERT_TRUE(WaitUntil([&] { return window.Idle() && window.data().pair.has_value(); }, 30000));
  const auto pairs = review::PairsOf(window.data().images);
  ASSERT_GE(pairs.size(), 20u);
  long rss_after_first_kb = 0;
  for (int round = 0; round < 3; ++round) {
    for (const auto& [plan, pose] : pairs) {
      window.SelectPair(plan, pose);
      ASSERT_TRUE(WaitUntil([&] { return window.Idle(); }, 20000));
      ASSERT_TRUE(window.data().pair && window.data().pair->plan == plan &&
                  window.data().pair->pose == pose);
      ASSERT_LE(cache.bytes(), kCacheBytes);
    }
    if (round == 0) rss_after_first_kb = testing::StatusKb(::getpid(), "VmRSS");
  }
  const long rss_end_kb = testing::StatusKb(::getpid(), "VmRSS");
  std::printf("RSS after one round of %zu pairs %ld kB, after three %ld kB\n", pairs.size(),
              rss_after_first_kb, rss_end_kb);
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer holds freed memory in quarantine (hundreds of MiB): resident memory says
  // nothing of leaks there, which LeakSanitizer checks at exit instead.
  (void)rss_end_kb;
#else
  EXPECT_LT(rss_end_kb - rss_after_first_kb, 16 * 1024);
#endif
}

TEST_F(ReviewWindow, AnUnreachableServerIsSaidAndTheWindowStaysLive) {
  review::GroundApi api("127.0.0.1:1", "token-val-viewer", 1500);
  review::MainWindow window(&api, &cache_, 0);
  window.show();
  const auto start = std::chrono::steady_clock::now();
  // The window is painted while the call is out.
  QCoreApplication::processEvents();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(500));
  ASSERT_TRUE(WaitUntil([&] { return window.Idle(); }, 10000));
  EXPECT_TRUE(window.message().contains("unreachable") || window.message().contains("in time"))
      << window.message().toStdString();
}

// Its own ground server, whose rover is out of contact: an approved plan stays signed.
// The app open on a stack that keeps working: each sol a rock is designated, the lowest
// predicted proposal approved and executed, its images downlinked; the window reloads on its
// 1 s timer and is moved to the newest pair and target. Its resident memory must level off (the
// image cache is bounded; what grows with the database is small). VGM_REVIEW_SOAK_S sets how
// long (ctest: 40 s; deploy/review_soak.sh runs an hour), VGM_REVIEW_SOAK_CSV where each sol's
// RSS goes.
TEST_F(ReviewWindow, MemoryLevelsOffOverASolSequence) {
  const char* seconds_env = std::getenv("VGM_REVIEW_SOAK_S");
  const int seconds = seconds_env ? std::atoi(seconds_env) : 40;
  ASSERT_GT(seconds, 0);
  constexpr size_t kCacheBytes = size_t{8} << 20;
  review::ImageCache cache(kCacheBytes);
  review::GroundApi api(ground_->address(), testing::GroundUsers().at("val").second, 20000);
  review::MainWindow window(&api, &cache, 1000);
  window.show();
  ASSERT_TRUE(WaitUntil([&] { return window.Idle() && window.data().pair.has_value(); }, 30000));
  std::FILE* csv = nullptr;
  if (const char* path = std::getenv("VGM_REVIEW_SOAK_CSV")) {
    csv = std::fopen(path, "w");
    if (csv) std::fprintf(csv, "elapsed_s,sol,images,rss_kb,cache_bytes\n");
  }
  const NominalSystem& nominal = rover_->nominal();
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<std::pair<double, long>> rss;  // (elapsed s, kB) after each sol
  for (int k = 0; elapsed_s() < seconds; ++k) {
    // The next sol no plan has taken (earlier tests approved some).
    const int64_t rover_sol = rover_->GetStatus().sol();
    int64_t sol = rover_sol + 1;
    {
      v1::TimelineRequest newest;
      newest.set_limit(100);
      newest.set_newest(true);
      v1::Timeline timeline;
      const grpc::Status listed =
          ground_->stub().GetTimeline(GroundHarness::As("quinn").get(), newest, &timeline);
      ASSERT_TRUE(listed.ok()) << listed.error_message();
      for (const v1::Plan& plan : timeline.plans()) sol = std::max(sol, plan.sol() + 1);
    }
    const Eigen::Vector3d p(0.78 + 0.05 * (k % 4), -0.19 + 0.05 * ((k / 4) % 4),
                            -0.02 + 0.04 * (k % 3));
    v1::Target rock;
    ASSERT_TRUE(ground_->stub()
                    .Designate(GroundHarness::As("sam").get(),
                               GroundHarness::PixelsOf("soak rock " + std::to_string(k),
                                                       nominal.left, nominal.right, p),
                               &rock)
                    .ok());
    const v1::ProposalList proposals = ground_->Propose(rock.id());
    const v1::Proposal* best = nullptr;
    for (const v1::Proposal& candidate : proposals.proposals()) {
      if (candidate.q_rad_size() == 0) continue;
      if (!best || candidate.predicted_residual_mm() < best->predicted_residual_mm())
        best = &candidate;
    }
    ASSERT_NE(best, nullptr);
    v1::DecideRequest decide;
    decide.set_proposal_id(best->id());
    decide.set_approve(true);
    decide.set_sol(sol);
    decide.set_reason("soak: lowest predicted residual");
    v1::DecideReply approved;
    const grpc::Status decided =
        ground_->stub().Decide(GroundHarness::As("pat").get(), decide, &approved);
    ASSERT_TRUE(decided.ok()) << decided.error_message();
    // The ground uplinks it on its next pull; then the rover's sol begins and it executes.
    (void)ground_->Sync();
    ASSERT_TRUE(rover_->AdvanceSol(sol - rover_sol).ok());
    const uint64_t sequence = approved.plan().sequence();
    // Polled every 250 ms as another user: every user has a call budget (Access), and the
    // window (the viewer's) spends its own.
    auto last_poll = std::chrono::steady_clock::now() - std::chrono::seconds(1);
    ASSERT_TRUE(WaitUntil(
        [&] {
          if (std::chrono::steady_clock::now() - last_poll < std::chrono::milliseconds(250))
            return false;
          last_poll = std::chrono::steady_clock::now();
          v1::TimelineRequest this_plan;
          this_plan.set_after_sequence(sequence - 1);
          this_plan.set_limit(1);
          v1::Timeline timeline;
          (void)ground_->Sync();
          if (!ground_->stub()
                   .GetTimeline(GroundHarness::As("quinn").get(), this_plan, &timeline)
                   .ok())
            return false;
          for (const v1::Plan& plan : timeline.plans()) {
            if (plan.sequence() == sequence)
              return plan.state() == "executed" && plan.poses_downlinked() == plan.poses();
          }
          return false;
        },
        60000))
        << "sol " << sol << " plan " << sequence;
    ASSERT_TRUE(WaitUntil([&] { return window.Idle(); }, 20000));
    const auto pairs = review::PairsOf(window.data().images);
    if (!pairs.empty()) window.SelectPair(pairs.back().first, pairs.back().second);
    window.SelectTarget(rock.id());
    ASSERT_TRUE(WaitUntil([&] { return window.Idle(); }, 20000));
    ASSERT_LE(cache.bytes(), kCacheBytes);
    rss.emplace_back(elapsed_s(), testing::StatusKb(::getpid(), "VmRSS"));
    if (csv) {
      std::fprintf(csv, "%.1f,%lld,%zu,%ld,%zu\n", rss.back().first, static_cast<long long>(sol),
                   window.data().images.size(), rss.back().second, cache.bytes());
      std::fflush(csv);
    }
  }
  if (csv) std::fclose(csv);
  ASSERT_GE(rss.size(), 4u) << "too few sols to judge";
  // Levelling off: the second half's peak against the first half's.
  long early = 0, late = 0;
  for (size_t i = 0; i < rss.size(); ++i) {
    long& peak = i < rss.size() / 2 ? early : late;
    peak = std::max(peak, rss[i].second);
  }
  std::printf(
      "%zu sols in %.0f s: RSS %ld kB after the first, peak %ld kB in the first half, "
      "%ld kB in the second\n",
      rss.size(), elapsed_s(), rss.front().second, early, late);
#if defined(__SANITIZE_ADDRESS__)
  (void)late;  // quarantine: see MemoryStaysBoundedOverManyPairs
#else
  EXPECT_LT(late - early, 8 * 1024);
#endif
}

TEST(ReviewWithdraw, APlannerWithdrawsAPlanTheRoverHasNotReceivedThroughTheButton) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("vgm_review_withdraw_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  GroundHarness ground(dir, GenerateKeyPair());
  ground.WriteGrid({0.75, 0.87}, {-0.22, -0.10}, {0.07});
  nlohmann::json config = ground.Config("127.0.0.1:1");
  config["rpc_timeout_ms"] = 1000;
  ASSERT_EQ(ground.Start(config), "");
  v1::CalibrationRequest calibrate;
  calibrate.set_sol(2);
  calibrate.set_reason("before the pass");
  v1::DecideReply approved;
  const grpc::Status planned =
      ground.stub().PlanCalibration(GroundHarness::As("pat").get(), calibrate, &approved);
  ASSERT_TRUE(planned.ok()) << planned.error_code() << " " << planned.error_message() << "\n"
                            << ground.process().Log();
  ASSERT_EQ(approved.plan().state(), "signed");

  review::ImageCache cache(size_t{16} << 20);
  review::GroundApi api(ground.address(), testing::GroundUsers().at("pat").second, 20000);
  review::MainWindow window(&api, &cache, 0);
  window.show();
  ASSERT_TRUE(WaitUntil([&] { return window.Idle(); }, 30000));
  auto* withdrawable = window.findChild<QComboBox*>("withdrawable");
  auto* withdraw = window.findChild<QPushButton*>("withdraw");
  ASSERT_NE(withdrawable, nullptr);
  ASSERT_NE(withdraw, nullptr);
  ASSERT_EQ(withdrawable->count(), 1);
  EXPECT_TRUE(withdrawable->itemText(0).contains(QString::fromStdString(approved.plan().plan_id())))
      << withdrawable->itemText(0).toStdString();
  window.findChild<QLineEdit*>("reason")->setText("the pass was lost");
  QTest::mouseClick(withdraw, Qt::LeftButton);
  ASSERT_TRUE(
      WaitUntil([&] { return window.Idle() && window.message().contains("withdrawn"); }, 30000))
      << window.message().toStdString();
  EXPECT_TRUE(window.message().contains("sol 2 is free again")) << window.message().toStdString();
  ASSERT_TRUE(WaitUntil([&] { return window.Idle() && withdrawable->count() == 0; }, 30000));
  EXPECT_FALSE(withdraw->isEnabled());
  v1::Timeline timeline;
  ASSERT_TRUE(ground.stub().GetTimeline(GroundHarness::As("val").get(), {}, &timeline).ok());
  ASSERT_EQ(timeline.plans_size(), 1);
  EXPECT_EQ(timeline.plans(0).state(), "rejected");
  EXPECT_EQ(timeline.plans(0).rover_reason(), "withdrawn by pat: the pass was lost");
  std::filesystem::remove_all(dir);
}

// A mission's targets outgrow any list: the window holds the newest kTargetsShown, says so, and
// still shows an older target when it is the one asked for.
TEST(ReviewLists, TheWindowHoldsTheNewestTargetsSaysSoAndStillOpensAnOlderOne) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("vgm_review_lists_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  GroundHarness ground(dir, GenerateKeyPair());
  ground.WriteGrid({0.75, 0.87}, {-0.22, -0.10}, {0.07});
  ASSERT_EQ(ground.Start(ground.Config("127.0.0.1:1")), "");
  const auto nominal = ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/testbed");
  ASSERT_TRUE(nominal.ok());
  const int count = review::kTargetsShown + 5;
  std::vector<int64_t> ids;
  for (int k = 0; k < count; ++k) {
    v1::Target target;
    const Eigen::Vector3d p(0.78 + 0.0005 * k, -0.15, 0.02);
    const grpc::Status made =
        ground.stub().Designate(GroundHarness::As("sam").get(),
                                GroundHarness::PixelsOf("listed rock " + std::to_string(k),
                                                        nominal->left, nominal->right, p),
                                &target);
    ASSERT_TRUE(made.ok()) << k << ": " << made.error_message();
    ids.push_back(target.id());
  }
  review::ImageCache cache(size_t{16} << 20);
  review::GroundApi api(ground.address(), testing::GroundUsers().at("val").second, 20000);
  review::MainWindow window(&api, &cache, 0);
  window.show();
  ASSERT_TRUE(WaitUntil([&] { return window.Idle() && !window.data().targets.empty(); }, 30000));
  auto* list = window.findChild<QListWidget*>("targets");
  auto* label = window.findChild<QLabel*>("targets_label");
  ASSERT_NE(list, nullptr);
  ASSERT_NE(label, nullptr);
  EXPECT_EQ(list->count(), review::kTargetsShown);
  EXPECT_EQ(window.data().targets.front().id(), ids[5]);
  EXPECT_TRUE(
      label->text().contains(QString("newest %1 of %2").arg(review::kTargetsShown).arg(count)))
      << label->text().toStdString();
  window.SelectTarget(ids[0]);  // older than the list
  ASSERT_TRUE(WaitUntil([&] { return window.Idle() && window.data().target.has_value(); }, 30000))
      << window.message().toStdString();
  EXPECT_EQ(window.data().target->id(), ids[0]);
  EXPECT_EQ(list->count(), review::kTargetsShown + 1);
  EXPECT_EQ(list->currentRow(), 0);
  Screenshot(&window, "newest_targets");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vgm
