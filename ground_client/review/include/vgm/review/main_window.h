// vgm-review's window: the stereo pair, the targets, designation by clicking (science), the
// proposals with their overlays, decisions (planners), the timeline, charts and the audit log.
// Every server call runs on a worker thread with the API's deadline; the window stays live and
// says what failed.
#pragma once

#include <QMainWindow>
#include <QThreadPool>
#include <atomic>
#include <functional>
#include <optional>

#include "vgm/review/ground_api.h"
#include "vgm/review/image_view.h"
#include "vgm/review/review_data.h"

class QComboBox;
class QLabel;
class QTabWidget;
class QLineEdit;
class QListWidget;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTableWidget;
class QTimer;

namespace vgm::review {

// A panel that draws with one of render.h's functions (the charts).
class DrawnWidget : public QWidget {
 public:
  explicit DrawnWidget(std::function<void(QPainter&, const QRectF&)> draw,
                       QWidget* parent = nullptr)
      : QWidget(parent), draw_(std::move(draw)) {}

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  std::function<void(QPainter&, const QRectF&)> draw_;
};

// Where the right ring goes when the server found no match: the middle of the epipolar curve's
// part inside the right image (of all of it when none is inside).
std::optional<QPointF> HandleOnCurve(const v1::StereoMatch& match, QSize image);

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  MainWindow(GroundApi* api, ImageCache* cache, int refresh_ms, QWidget* parent = nullptr);
  ~MainWindow() override;

  // For tests and the screenshots: no call in flight.
  bool Idle() const { return pending_ == 0; }
  const ReviewData& data() const { return data_; }
  ImageView* left_view() const { return left_view_; }
  ImageView* right_view() const { return right_view_; }
  QString message() const;
  const std::optional<v1::StereoMatch>& match() const { return match_; }

  // Loads everything again (the selected target and pair kept).
  void Reload();
  void SelectTarget(int64_t target_id);
  void SelectProposal(int64_t proposal_id);
  void SelectPair(uint64_t plan, int pose);
  // Both images centred on the selected target, close enough to see the ellipses.
  void ZoomToTarget();

 private:
  // Runs `work` on a worker; `done` gets its result on the GUI thread.
  template <typename Result>
  void RunAsync(std::function<Result()> work, std::function<void(Result)> done);
  void Apply(const ReviewData& data);
  void BuildRolePanels(const std::string& role);
  void ShowMessage(const QString& text, bool error);
  void ShowFailure(const QString& what, const grpc::Status& status);
  void OnLeftClicked(QPointF uv);
  void OnRightHandleMoved(QPointF uv);
  void Submit();
  void Propose();
  void Decide(bool approve);
  void Calibrate();
  void Withdraw();
  void RefreshOverlays();
  void FillTables();

  GroundApi* api_;
  ImageCache* cache_;
  QThreadPool pool_;
  std::atomic<int> pending_{0};
  int load_generation_ = 0;  // the newest Reload's; GUI thread only
  ReviewData data_;
  int64_t target_id_ = 0;
  int64_t proposal_id_ = 0;
  std::optional<std::pair<uint64_t, int>> pair_;
  std::string role_;  // empty until the server named it

  // Designation in progress.
  std::optional<QPointF> left_pixel_;
  std::optional<v1::StereoMatch> match_;
  bool right_dragged_ = false;

  ImageView* left_view_ = nullptr;
  ImageView* right_view_ = nullptr;
  QComboBox* pairs_ = nullptr;
  QLabel* status_ = nullptr;
  QLabel* cursor_ = nullptr;
  QLabel* message_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QListWidget* targets_ = nullptr;
  QLabel* targets_label_ = nullptr;  // says when only the newest are listed
  QTabWidget* tabs_ = nullptr;
  QTableWidget* proposals_ = nullptr;
  QTableWidget* timeline_ = nullptr;
  QTableWidget* audit_ = nullptr;
  QWidget* side_ = nullptr;
  // Science only.
  QLineEdit* name_ = nullptr;
  QLabel* match_label_ = nullptr;
  QPushButton* submit_ = nullptr;
  // Science and planners.
  QPushButton* propose_ = nullptr;
  // Planners only.
  QSpinBox* sol_ = nullptr;
  QLineEdit* reason_ = nullptr;
  QPushButton* approve_ = nullptr;
  QPushButton* reject_ = nullptr;
  QPushButton* calibrate_ = nullptr;
  QComboBox* withdrawable_ = nullptr;  // approved plans the rover has not received
  QPushButton* withdraw_ = nullptr;
  QTimer* timer_ = nullptr;
  bool filling_ = false;  // tables being filled: selection signals are ours
};

}  // namespace vgm::review
