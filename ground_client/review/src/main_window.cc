#include "vgm/review/main_window.h"

#include <QComboBox>
#include <QDateTime>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPainter>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimeZone>
#include <QTimer>
#include <QToolBar>
#include <QVBoxLayout>
#include <memory>

namespace vgm::review {
namespace {

QString Q(const std::string& s) { return QString::fromStdString(s); }

QTableWidget* MakeTable(const QStringList& header, QWidget* parent) {
  auto* table = new QTableWidget(0, static_cast<int>(header.size()), parent);
  table->setHorizontalHeaderLabels(header);
  table->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table->setSelectionBehavior(QAbstractItemView::SelectRows);
  table->setSelectionMode(QAbstractItemView::SingleSelection);
  table->verticalHeader()->setVisible(false);
  table->horizontalHeader()->setStretchLastSection(true);
  return table;
}

void SetRow(QTableWidget* table, int row, const QStringList& cells) {
  for (int c = 0; c < cells.size(); ++c) table->setItem(row, c, new QTableWidgetItem(cells[c]));
}

}  // namespace

std::optional<QPointF> HandleOnCurve(const v1::StereoMatch& match, QSize image) {
  std::vector<QPointF> inside, all;
  for (const v1::Pixel& p : match.epipolar_curve()) {
    all.emplace_back(p.u(), p.v());
    // Pixel centres are integers: the image spans -0.5 .. size - 0.5.
    if (p.u() >= -0.5 && p.v() >= -0.5 && p.u() < image.width() - 0.5 &&
        p.v() < image.height() - 0.5) {
      inside.push_back(all.back());
    }
  }
  const std::vector<QPointF>& from = inside.empty() ? all : inside;
  if (from.empty()) return std::nullopt;
  return from[from.size() / 2];
}

void DrawnWidget::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), Qt::white);
  draw_(painter, QRectF(rect()).adjusted(8, 8, -8, -8));
}

template <typename Result>
void MainWindow::RunAsync(std::function<Result()> work, std::function<void(Result)> done) {
  ++pending_;
  pool_.start([this, work = std::move(work), done = std::move(done)]() mutable {
    auto result = std::make_shared<Result>(work());
    // Back on the GUI thread; the window waits for its pool before it goes away.
    QMetaObject::invokeMethod(
        this,
        [this, result, done = std::move(done)]() {
          done(std::move(*result));
          --pending_;
        },
        Qt::QueuedConnection);
  });
}

MainWindow::MainWindow(GroundApi* api, ImageCache* cache, int refresh_ms, QWidget* parent)
    : QMainWindow(parent), api_(api), cache_(cache) {
  pool_.setMaxThreadCount(2);
  setWindowTitle("vgm-review — " + Q(api_->address()));

  auto* toolbar = addToolBar("pair");
  toolbar->setMovable(false);
  toolbar->addWidget(new QLabel(" stereo pair: ", this));
  pairs_ = new QComboBox(this);
  pairs_->setObjectName("pairs");
  pairs_->setMinimumContentsLength(28);
  toolbar->addWidget(pairs_);
  auto* refresh = toolbar->addAction("Refresh");
  auto* fit = toolbar->addAction("Fit images");
  auto* zoom = toolbar->addAction("Zoom to target");
  status_ = new QLabel(this);
  status_->setObjectName("status");
  toolbar->addSeparator();
  toolbar->addWidget(status_);

  left_view_ = new ImageView(this);
  left_view_->setObjectName("left_view");
  right_view_ = new ImageView(this);
  right_view_->setObjectName("right_view");
  auto* images = new QSplitter(Qt::Horizontal, this);
  images->addWidget(left_view_);
  images->addWidget(right_view_);

  side_ = new QWidget(this);
  auto* side = new QVBoxLayout(side_);
  targets_label_ = new QLabel("<b>Targets</b>", side_);
  targets_label_->setObjectName("targets_label");
  side->addWidget(targets_label_);
  targets_ = new QListWidget(side_);
  targets_->setObjectName("targets");
  side->addWidget(targets_, 1);
  side->addWidget(new QLabel("<b>Proposals</b> of the selected target", side_));
  proposals_ = MakeTable(
      {"algorithm", "id", "status", "predicted (mm)", "online", "joint command / note"}, side_);
  proposals_->setObjectName("proposals");
  side->addWidget(proposals_, 2);
  message_ = new QLabel(side_);
  message_->setObjectName("message");
  message_->setWordWrap(true);
  message_->setTextInteractionFlags(Qt::TextSelectableByMouse);

  auto* top = new QSplitter(Qt::Horizontal, this);
  top->addWidget(images);
  top->addWidget(side_);
  top->setStretchFactor(0, 3);
  top->setStretchFactor(1, 1);
  top->setSizes({1000, 500});  // the images are what a person looks at

  auto* tabs = new QTabWidget(this);
  tabs_ = tabs;
  tabs->setObjectName("tabs");
  timeline_ = MakeTable(
      {"sol", "seq", "plan", "kind", "algorithm", "state", "poses", "predicted (mm)",
       "achieved (mm)", "predicted (px)", "achieved (px)", "approved by", "reason", "rover"},
      tabs);
  timeline_->setObjectName("timeline");
  tabs->addTab(timeline_, "Timeline");
  tabs->addTab(
      new DrawnWidget(
          [this](QPainter& p, const QRectF& r) { DrawResidualChart(p, r, data_.plans); }, tabs),
      "Residual over sols");
  tabs->addTab(new DrawnWidget(
                   [this](QPainter& p, const QRectF& r) {
                     DrawModelChart(p, r, data_.status, data_.residuals);
                   },
                   tabs),
               "Calibration");
  audit_ = MakeTable({"id", "time", "user", "action", "detail"}, tabs);
  audit_->setObjectName("audit");
  tabs->addTab(audit_, "Audit");

  auto* whole = new QSplitter(Qt::Vertical, this);
  whole->addWidget(top);
  whole->addWidget(tabs);
  whole->setStretchFactor(0, 3);
  whole->setStretchFactor(1, 1);
  whole->setSizes({700, 250});
  setCentralWidget(whole);
  cursor_ = new QLabel(this);
  statusBar()->addWidget(cursor_, 1);
  progress_ = new QProgressBar(this);
  progress_->setObjectName("progress");
  progress_->setTextVisible(true);
  progress_->setMinimumWidth(420);
  progress_->setVisible(false);
  statusBar()->addPermanentWidget(progress_);
  statusBar()->addPermanentWidget(message_, 2);

  connect(refresh, &QAction::triggered, this, &MainWindow::Reload);
  connect(fit, &QAction::triggered, this, [this] {
    left_view_->FitToWindow();
    right_view_->FitToWindow();
  });
  connect(zoom, &QAction::triggered, this, &MainWindow::ZoomToTarget);
  connect(pairs_, &QComboBox::activated, this, [this](int index) {
    const QVariantList key = pairs_->itemData(index).toList();
    SelectPair(key[0].toULongLong(), key[1].toInt());
  });
  connect(targets_, &QListWidget::currentRowChanged, this, [this](int row) {
    if (filling_ || row < 0 || row >= static_cast<int>(data_.targets.size())) return;
    SelectTarget(data_.targets[static_cast<size_t>(row)].id());
  });
  connect(proposals_, &QTableWidget::currentCellChanged, this, [this](int row, int, int, int) {
    if (filling_ || row < 0 || row >= static_cast<int>(data_.proposals.size())) return;
    proposal_id_ = data_.proposals[static_cast<size_t>(row)].id();
  });
  for (ImageView* view : {left_view_, right_view_}) {
    connect(view, &ImageView::CursorMoved, this, [this, view](QPointF uv, int value) {
      cursor_->setText(QString("%1  (u, v) = (%2, %3)%4")
                           .arg(view == left_view_ ? "left" : "right")
                           .arg(uv.x(), 0, 'f', 2)
                           .arg(uv.y(), 0, 'f', 2)
                           .arg(value >= 0 ? QString("  value %1").arg(value) : QString()));
    });
  }
  connect(left_view_, &ImageView::Clicked, this, &MainWindow::OnLeftClicked);
  connect(right_view_, &ImageView::HandleMoved, this, &MainWindow::OnRightHandleMoved);
  // The left ring dropped elsewhere is a new left pixel: matched again.
  connect(left_view_, &ImageView::HandleMoved, this, &MainWindow::OnLeftClicked);

  timer_ = new QTimer(this);
  connect(timer_, &QTimer::timeout, this, [this] {
    if (Idle()) Reload();
  });
  if (refresh_ms > 0) timer_->start(refresh_ms);
  resize(1500, 950);
  Reload();
}

MainWindow::~MainWindow() {
  timer_->stop();
  pool_.waitForDone();
}

QString MainWindow::message() const { return message_->text(); }

void MainWindow::ShowMessage(const QString& text, bool error) {
  message_->setStyleSheet(error ? "color: #b00020;" : "color: #006400;");
  message_->setText(text);
}

void MainWindow::ShowFailure(const QString& what, const grpc::Status& status) {
  ShowMessage(what + ": " + Q(Describe(status, api_->address())), true);
}

void MainWindow::Reload() {
  LoadRequest request;
  request.target_id = target_id_;
  request.pair = pair_;
  const int generation = ++load_generation_;
  RunAsync<Reply<ReviewData>>(
      [this, request] { return LoadReview(*api_, *cache_, request); },
      [this, generation](Reply<ReviewData> reply) {
        // An older load answering late must not undo a newer one.
        if (generation != load_generation_) return;
        if (!reply.ok()) {
          ShowFailure("cannot load the review", reply.status);
          return;
        }
        const bool new_target =
            reply.value.target && (!data_.target || data_.target->id() != reply.value.target->id());
        Apply(reply.value);
        if (new_target) ZoomToTarget();
      });
}

void MainWindow::SelectTarget(int64_t target_id) {
  if (target_id == target_id_) return;
  target_id_ = target_id;
  proposal_id_ = 0;
  pair_.reset();  // the target's own pair
  left_pixel_.reset();
  match_.reset();
  Reload();
}

void MainWindow::SelectPair(uint64_t plan, int pose) {
  pair_ = std::pair{plan, pose};
  left_pixel_.reset();
  match_.reset();
  Reload();
}

void MainWindow::SelectProposal(int64_t proposal_id) {
  proposal_id_ = proposal_id;
  for (size_t i = 0; i < data_.proposals.size(); ++i) {
    if (data_.proposals[i].id() == proposal_id) proposals_->selectRow(static_cast<int>(i));
  }
}

void MainWindow::Apply(const ReviewData& data) {
  data_ = data;
  if (role_.empty()) BuildRolePanels(data_.status.role());
  status_->setText(QString("  %1 (%2) · rover sol %3 %4 · %5 images · %6 samples")
                       .arg(Q(data_.status.user()), Q(data_.status.role()))
                       .arg(data_.status.rover_sol())
                       .arg(data_.status.rover_reachable() ? "" : "(unreachable)")
                       .arg(data_.status.images())
                       .arg(data_.status.samples()));
  // Long work in view: the newest plan still executing or not yet through the detector.
  const v1::Plan* busy = nullptr;
  for (const v1::Plan& p : data_.plans) {
    if (p.state() == "executing" ||
        (p.state() == "executed" && p.poses_observed() < p.poses_done())) {
      busy = &p;
    }
  }
  progress_->setVisible(busy != nullptr);
  if (busy) {
    progress_->setRange(0, std::max(busy->poses(), 1));
    progress_->setValue(busy->poses_observed());
    progress_->setFormat(QString("%1: %2 of %3 poses executed, %4 downlinked, %5 detected")
                             .arg(Q(busy->plan_id()))
                             .arg(busy->poses_done())
                             .arg(busy->poses())
                             .arg(busy->poses_downlinked())
                             .arg(busy->poses_observed()));
  }
  if (data_.pair) {
    left_view_->SetImage(data_.pair->left.display, data_.pair->left.raw);
    right_view_->SetImage(data_.pair->right.display, data_.pair->right.raw);
  }
  FillTables();
  RefreshOverlays();
}

void MainWindow::ZoomToTarget() {
  if (!data_.target) return;
  const v1::Pixel* pixels[2] = {&data_.target->left(), &data_.target->right()};
  ImageView* views[2] = {left_view_, right_view_};
  for (int k = 0; k < 2; ++k) {
    // 40 image pixels across: the proposals' ellipses are a few pixels wide.
    ViewTransform view;
    view.zoom = std::max(1.0, views[k]->width() / 40.0);
    view.origin = QPointF(pixels[k]->u(), pixels[k]->v()) -
                  QPointF(views[k]->width(), views[k]->height()) / (2 * view.zoom);
    views[k]->SetView(view);
  }
}

void MainWindow::FillTables() {
  filling_ = true;
  if (withdrawable_) {
    const QVariant chosen = withdrawable_->currentData();
    withdrawable_->clear();
    for (const v1::Plan& p : data_.plans) {
      if (p.state() != "signed") continue;
      withdrawable_->addItem(
          QString("sol %1 · %2 (sequence %3)").arg(p.sol()).arg(Q(p.plan_id())).arg(p.sequence()),
          QVariant::fromValue<qulonglong>(p.sequence()));
      if (chosen.isValid() && chosen.toULongLong() == p.sequence()) {
        withdrawable_->setCurrentIndex(withdrawable_->count() - 1);
      }
    }
    withdraw_->setEnabled(withdrawable_->count() > 0);
  }
  pairs_->clear();
  const auto pairs = PairsOf(data_.images);
  for (auto it = pairs.rbegin(); it != pairs.rend(); ++it) {
    int64_t sol = -1;
    for (const v1::ImageInfo& i : data_.images) {
      if (i.plan() == it->first && i.pose() == it->second) sol = i.sol();
    }
    pairs_->addItem(QString("sol %1 · plan %2 pose %3").arg(sol).arg(it->first).arg(it->second),
                    QVariantList{QVariant::fromValue<qulonglong>(it->first), it->second});
    if (data_.pair && data_.pair->plan == it->first && data_.pair->pose == it->second) {
      pairs_->setCurrentIndex(pairs_->count() - 1);
    }
  }
  const auto newest_of = [](int64_t total, int limit) {
    return total > limit ? QString(" (newest %1 of %2)").arg(limit).arg(total) : QString();
  };
  targets_label_->setText("<b>Targets</b>" + newest_of(data_.targets_total, kTargetsShown));
  tabs_->setTabText(0, "Timeline" + newest_of(data_.plans_total, kPlansShown));
  targets_->clear();
  // LoadReview puts a selected target older than the newest page in front of it.
  const bool older_first = data_.targets.size() > static_cast<size_t>(kTargetsShown);
  for (const v1::Target& t : data_.targets) {
    const bool older = older_first && targets_->count() == 0;
    targets_->addItem(QString("%1  %2  (by %3%4)%5")
                          .arg(t.id())
                          .arg(Q(t.name()))
                          .arg(Q(t.designated_by()))
                          .arg(t.correlation_score() > 0
                                   ? QString(", match %1").arg(t.correlation_score(), 0, 'f', 2)
                                   : QString())
                          .arg(older ? "  · older than the list, shown as selected" : ""));
    if (t.id() == target_id_) targets_->setCurrentRow(targets_->count() - 1);
  }
  proposals_->setRowCount(static_cast<int>(data_.proposals.size()));
  for (size_t i = 0; i < data_.proposals.size(); ++i) {
    const v1::Proposal& p = data_.proposals[i];
    QStringList q;
    for (double x : p.q_rad()) q << QString::number(x, 'f', 4);
    SetRow(proposals_, static_cast<int>(i),
           {Q(p.algorithm()), QString::number(p.id()), Q(p.status()),
            p.q_rad_size() ? QString::number(p.predicted_residual_mm(), 'f', 2) : "-",
            QString::number(p.online_samples()), p.q_rad_size() ? q.join(" ") : Q(p.note())});
    proposals_->item(static_cast<int>(i), 0)->setForeground(AlgorithmColor(p.algorithm()));
    if (p.id() == proposal_id_) proposals_->selectRow(static_cast<int>(i));
  }
  timeline_->setRowCount(static_cast<int>(data_.plans.size()));
  for (size_t i = 0; i < data_.plans.size(); ++i) {
    const v1::Plan& p = data_.plans[i];
    const auto mm = [](double x) { return x < 0 ? QString("-") : QString::number(x, 'f', 2); };
    SetRow(timeline_, static_cast<int>(i),
           {QString::number(p.sol()), QString::number(p.sequence()), Q(p.plan_id()), Q(p.kind()),
            Q(p.algorithm()), Q(p.state()),
            QString("%1/%2 (%3 found)").arg(p.poses_done()).arg(p.poses()).arg(p.poses_detected()),
            mm(p.predicted_residual_mm()), mm(p.achieved_mm()), mm(p.predicted_px()),
            mm(p.achieved_px()), Q(p.approved_by()), Q(p.reason()), Q(p.rover_reason())});
  }
  audit_->setRowCount(static_cast<int>(data_.audit.size()));
  for (size_t i = 0; i < data_.audit.size(); ++i) {
    const v1::AuditEntry& a = data_.audit[data_.audit.size() - 1 - i];  // newest first
    SetRow(audit_, static_cast<int>(i),
           QStringList{
               QString::number(a.id()),
               QDateTime::fromMSecsSinceEpoch(a.unix_ms(), QTimeZone::utc()).toString(Qt::ISODate),
               Q(a.user()), Q(a.action()), Q(a.detail())});
  }
  filling_ = false;
  for (QWidget* chart : findChildren<DrawnWidget*>()) chart->update();
}

void MainWindow::BuildRolePanels(const std::string& role) {
  role_ = role;
  auto* layout = static_cast<QVBoxLayout*>(side_->layout());
  if (role == "science" || role == "planner") {
    propose_ = new QPushButton("Propose (every algorithm)", side_);
    propose_->setObjectName("propose");
    layout->insertWidget(4, propose_);
    connect(propose_, &QPushButton::clicked, this, &MainWindow::Propose);
  }
  if (role == "science") {
    auto* box = new QGroupBox("Designate: click the rock in the left image", side_);
    auto* form = new QFormLayout(box);
    name_ = new QLineEdit(box);
    name_->setObjectName("target_name");
    name_->setMaxLength(64);
    match_label_ = new QLabel("no pixel chosen", box);
    match_label_->setObjectName("match_label");
    match_label_->setWordWrap(true);
    submit_ = new QPushButton("Designate target", box);
    submit_->setObjectName("designate");
    form->addRow("name", name_);
    form->addRow("match", match_label_);
    form->addRow(submit_);
    layout->insertWidget(2, box);
    connect(submit_, &QPushButton::clicked, this, &MainWindow::Submit);
  }
  if (role == "planner") {
    auto* box = new QGroupBox("Decide", side_);
    auto* form = new QFormLayout(box);
    sol_ = new QSpinBox(box);
    sol_->setObjectName("sol");
    sol_->setRange(0, 1000000);
    sol_->setValue(static_cast<int>(data_.status.rover_sol() + 1));
    reason_ = new QLineEdit(box);
    reason_->setObjectName("reason");
    reason_->setMaxLength(500);
    approve_ = new QPushButton("Approve for sol", box);
    approve_->setObjectName("approve");
    reject_ = new QPushButton("Reject", box);
    reject_->setObjectName("reject");
    calibrate_ = new QPushButton("Plan calibration sweep for sol", box);
    calibrate_->setObjectName("calibrate");
    // An approved plan not yet uplinked (the rover out of contact) can still be withdrawn.
    withdrawable_ = new QComboBox(box);
    withdrawable_->setObjectName("withdrawable");
    withdraw_ = new QPushButton("Withdraw plan", box);
    withdraw_->setObjectName("withdraw");
    auto* buttons = new QHBoxLayout();
    buttons->addWidget(approve_);
    buttons->addWidget(reject_);
    form->addRow("sol", sol_);
    form->addRow("reason", reason_);
    form->addRow(buttons);
    form->addRow(calibrate_);
    form->addRow("not uplinked", withdrawable_);
    form->addRow(withdraw_);
    layout->addWidget(box);
    connect(approve_, &QPushButton::clicked, this, [this] { Decide(true); });
    connect(reject_, &QPushButton::clicked, this, [this] { Decide(false); });
    connect(calibrate_, &QPushButton::clicked, this, &MainWindow::Calibrate);
    connect(withdraw_, &QPushButton::clicked, this, &MainWindow::Withdraw);
  }
}

void MainWindow::RefreshOverlays() {
  PanelOverlay left = OverlayFor(data_, false);
  PanelOverlay right = OverlayFor(data_, true);
  if (match_) {
    for (const v1::Pixel& p : match_->epipolar_curve()) right.curve.emplace_back(p.u(), p.v());
  }
  left_view_->SetOverlay(left);
  right_view_->SetOverlay(right);
  left_view_->SetHandle(left_pixel_);
  if (!left_pixel_) right_view_->SetHandle(std::nullopt);
}

void MainWindow::OnLeftClicked(QPointF uv) {
  if (role_ != "science" || !data_.pair) return;
  left_pixel_ = uv;
  match_.reset();
  right_dragged_ = false;
  match_label_->setText("matching…");
  RefreshOverlays();
  const uint64_t plan = data_.pair->plan;
  const int pose = data_.pair->pose;
  RunAsync<Reply<v1::StereoMatch>>(
      [this, uv, plan, pose] { return api_->Match(uv.x(), uv.y(), plan, pose); },
      [this, uv](Reply<v1::StereoMatch> reply) {
        if (!left_pixel_ || *left_pixel_ != uv) return;  // a newer click
        if (!reply.ok()) {
          match_label_->setText("cannot match: " + Q(Describe(reply.status, api_->address())));
          match_label_->setStyleSheet("color: #b00020;");
          return;
        }
        match_ = reply.value;
        if (match_->matched()) {
          match_label_->setText(
              QString("right (%1, %2), score %3%4")
                  .arg(match_->right().u(), 0, 'f', 2)
                  .arg(match_->right().v(), 0, 'f', 2)
                  .arg(match_->score(), 0, 'f', 3)
                  .arg(match_->second_score() >= 0
                           ? QString(", next peak %1").arg(match_->second_score(), 0, 'f', 3)
                           : QString()));
          match_label_->setStyleSheet("");
          right_view_->SetHandle(QPointF(match_->right().u(), match_->right().v()));
        } else {
          // The server's reason says what it is ("no match: ...", "ambiguous: ...").
          match_label_->setText(Q(match_->refusal()) + " — drag the right marker onto the rock");
          match_label_->setStyleSheet("color: #b00020;");
          // A handle to drag, on the middle of the curve's part inside the right image.
          const QSize size = data_.pair ? data_.pair->right.raw.size() : QSize();
          if (auto mid = HandleOnCurve(*match_, size)) right_view_->SetHandle(*mid);
        }
        RefreshOverlays();
      });
}

void MainWindow::OnRightHandleMoved(QPointF uv) {
  right_dragged_ = true;
  match_label_->setText(
      QString("right (%1, %2), placed by hand").arg(uv.x(), 0, 'f', 2).arg(uv.y(), 0, 'f', 2));
  match_label_->setStyleSheet("");
}

void MainWindow::Submit() {
  if (!left_pixel_ || !data_.pair) {
    ShowMessage("click the target in the left image first", true);
    return;
  }
  const std::string name = name_->text().trimmed().toStdString();
  if (name.empty()) {
    ShowMessage("name the target", true);
    return;
  }
  const bool by_hand = right_dragged_ || !match_ || !match_->matched();
  if (by_hand && !right_view_->handle()) {
    ShowMessage("no right pixel: drag the right marker onto the rock", true);
    return;
  }
  std::optional<std::pair<double, double>> right;
  if (by_hand) right = std::pair{right_view_->handle()->x(), right_view_->handle()->y()};
  const QPointF left = *left_pixel_;
  const uint64_t plan = data_.pair->plan;
  const int pose = data_.pair->pose;
  RunAsync<Reply<v1::Target>>(
      [this, name, left, right, plan, pose] {
        return api_->Designate(name, left.x(), left.y(), right, plan, pose);
      },
      [this](Reply<v1::Target> reply) {
        if (!reply.ok()) {
          ShowFailure("designation refused", reply.status);
          return;
        }
        ShowMessage(QString("target '%1' designated (id %2)")
                        .arg(Q(reply.value.name()))
                        .arg(reply.value.id()),
                    false);
        left_pixel_.reset();
        match_.reset();
        name_->clear();
        match_label_->setText("no pixel chosen");
        target_id_ = reply.value.id();
        Reload();
      });
}

void MainWindow::Propose() {
  if (target_id_ == 0) {
    ShowMessage("select a target first", true);
    return;
  }
  const int64_t target = target_id_;
  RunAsync<Reply<v1::ProposalList>>(
      [this, target] { return api_->Propose(target); },
      [this](Reply<v1::ProposalList> reply) {
        if (!reply.ok()) {
          ShowFailure("no proposals", reply.status);
          return;
        }
        ShowMessage(QString("%1 proposals computed").arg(reply.value.proposals_size()), false);
        Reload();
      });
}

void MainWindow::Decide(bool approve) {
  if (proposal_id_ == 0) {
    ShowMessage("select a proposal first", true);
    return;
  }
  const int64_t proposal = proposal_id_;
  const int64_t sol = sol_->value();
  const std::string reason = reason_->text().toStdString();
  RunAsync<Reply<v1::DecideReply>>(
      [this, proposal, approve, sol, reason] {
        return api_->Decide(proposal, approve, sol, reason);
      },
      [this, approve, proposal](Reply<v1::DecideReply> reply) {
        if (!reply.ok()) {
          ShowFailure(QString("%1 of proposal %2 refused")
                          .arg(approve ? "approval" : "rejection")
                          .arg(proposal),
                      reply.status);
          return;
        }
        if (approve) {
          ShowMessage(QString("approved: plan %1 (sequence %2) for sol %3, %4")
                          .arg(Q(reply.value.plan().plan_id()))
                          .arg(reply.value.plan().sequence())
                          .arg(reply.value.plan().sol())
                          .arg(Q(reply.value.plan().state())),
                      false);
        } else {
          ShowMessage(QString("proposal %1 rejected").arg(proposal), false);
        }
        Reload();
      });
}

void MainWindow::Withdraw() {
  if (withdrawable_->count() == 0) {
    ShowMessage("no approved plan is waiting for uplink", true);
    return;
  }
  const uint64_t sequence = withdrawable_->currentData().toULongLong();
  const std::string reason = reason_->text().toStdString();
  RunAsync<Reply<v1::DecideReply>>(
      [this, sequence, reason] { return api_->Withdraw(sequence, reason); },
      [this, sequence](Reply<v1::DecideReply> reply) {
        if (!reply.ok()) {
          ShowFailure(QString("withdrawal of sequence %1 refused").arg(sequence), reply.status);
          return;
        }
        ShowMessage(QString("withdrawn: plan %1 (sequence %2); sol %3 is free again")
                        .arg(Q(reply.value.plan().plan_id()))
                        .arg(reply.value.plan().sequence())
                        .arg(reply.value.plan().sol()),
                    false);
        Reload();
      });
}

void MainWindow::Calibrate() {
  const int64_t sol = sol_->value();
  const std::string reason = reason_->text().toStdString();
  RunAsync<Reply<v1::DecideReply>>([this, sol, reason] { return api_->Calibrate(sol, reason); },
                                   [this](Reply<v1::DecideReply> reply) {
                                     if (!reply.ok()) {
                                       ShowFailure("calibration refused", reply.status);
                                       return;
                                     }
                                     ShowMessage(
                                         QString("calibration sweep %1 for sol %2 (%3 poses)")
                                             .arg(Q(reply.value.plan().plan_id()))
                                             .arg(reply.value.plan().sol())
                                             .arg(reply.value.plan().poses()),
                                         false);
                                     Reload();
                                   });
}

}  // namespace vgm::review
