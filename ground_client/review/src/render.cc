#include "vgm/review/render.h"

#include <QFileInfo>
#include <QPainterPath>
#include <QPdfWriter>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "vgm/stereo/predicted_fiducial.h"

namespace vgm::review {
namespace {

const QColor kTargetColor(0, 230, 255);
const QColor kMatchColor(255, 200, 0);
const QColor kInk(20, 20, 20);
const QColor kGrid(200, 200, 200);

QString Fixed(double x, int digits) { return QString::number(x, 'f', digits); }

QString Mm(double x) { return x < 0 ? QString("-") : Fixed(x, 2); }

QPointF PixelOf(const v1::Pixel& p) { return {p.u(), p.v()}; }

Eigen::Matrix2d CovarianceOf(const v1::PixelCovariance& c) {
  Eigen::Matrix2d m;
  m << c.uu(), c.uv(), c.uv(), c.vv();
  return m;
}

void DrawLabel(QPainter& painter, const QPointF& at, const QString& text, const QColor& color) {
  const QFontMetricsF metrics(painter.font());
  const QRectF box(at.x(), at.y() - metrics.ascent(), metrics.horizontalAdvance(text) + 6,
                   metrics.height());
  painter.fillRect(box, QColor(0, 0, 0, 170));
  painter.setPen(color);
  painter.drawText(QPointF(at.x() + 3, at.y()), text);
}

// Columns of text: each row a list of cells, widths in fractions of the area's width.
void DrawTable(QPainter& painter, const QRectF& area, const QStringList& header,
               const std::vector<QStringList>& rows, const std::vector<double>& widths,
               const std::vector<QColor>& row_colors = {}) {
  painter.save();
  painter.setClipRect(area);
  const QFontMetricsF metrics(painter.font());
  const double line = metrics.height() * 1.25;
  const auto draw_row = [&](const QStringList& cells, double y, bool bold, const QColor& color) {
    QFont font = painter.font();
    font.setBold(bold);
    painter.setFont(font);
    double x = area.left();
    for (int c = 0; c < cells.size() && c < static_cast<int>(widths.size()); ++c) {
      const double w = widths[static_cast<size_t>(c)] * area.width();
      painter.setPen(c == 0 ? color : kInk);
      painter.drawText(QRectF(x, y, w - 4, line), Qt::AlignLeft | Qt::AlignVCenter,
                       QFontMetricsF(font).elidedText(cells[c], Qt::ElideRight, w - 6));
      x += w;
    }
  };
  double y = area.top();
  draw_row(header, y, true, kInk);
  y += line;
  painter.setPen(kGrid);
  painter.drawLine(QPointF(area.left(), y), QPointF(area.right(), y));
  for (size_t r = 0; r < rows.size() && y + line <= area.bottom(); ++r) {
    draw_row(rows[r], y, false, r < row_colors.size() ? row_colors[r] : kInk);
    y += line;
  }
  painter.restore();
}

QString Joints(const v1::Proposal& p) {
  QStringList q;
  for (double x : p.q_rad()) q << Fixed(x, 4);
  return q.join(" ");
}

}  // namespace

ViewTransform ViewTransform::Fit(QSize image, QSizeF panel) {
  ViewTransform t;
  if (image.isEmpty() || panel.isEmpty()) return t;
  t.zoom = std::min(panel.width() / image.width(), panel.height() / image.height());
  // Centre: the image's extent [-0.5, W - 0.5) in the middle of the panel.
  t.origin = QPointF(-0.5 - (panel.width() / t.zoom - image.width()) / 2,
                     -0.5 - (panel.height() / t.zoom - image.height()) / 2);
  return t;
}

ViewTransform ViewTransform::ZoomedAbout(const QPointF& anchor, double factor) const {
  ViewTransform t = *this;
  const QPointF uv = ToImage(anchor);
  t.zoom = std::clamp(zoom * factor, 0.05, 64.0);
  t.origin = QPointF(uv.x() - anchor.x() / t.zoom, uv.y() - anchor.y() / t.zoom);
  return t;
}

QColor AlgorithmColor(const std::string& algorithm) {
  static const std::map<std::string, QColor> colors = {
      {"flight", QColor(160, 160, 160)},     {"hips", QColor(230, 50, 50)},
      {"epec", QColor(50, 180, 60)},         {"dhtune", QColor(60, 110, 255)},
      {"epec-interp", QColor(150, 220, 60)}, {"joint", QColor(230, 60, 220)},
      {"auto", QColor(255, 140, 0)},
  };
  const auto it = colors.find(algorithm);
  if (it != colors.end()) return it->second;
  // Any other algorithm a server offers: a stable colour from its name.
  const size_t h = std::hash<std::string>()(algorithm);
  return QColor::fromHsv(static_cast<int>(h % 360), 200, 230);
}

PanelOverlay OverlayFor(const ReviewData& data, bool right_camera) {
  PanelOverlay overlay;
  if (data.pair) {
    overlay.caption = QString("%1 · sol %2 · plan %3 pose %4")
                          .arg(right_camera ? "right" : "left")
                          .arg(data.pair->sol)
                          .arg(data.pair->plan)
                          .arg(data.pair->pose);
  }
  if (!data.target) return overlay;
  // The target first: the proposals' dots, within a pixel of it, are drawn over its cross.
  const v1::Pixel& target = right_camera ? data.target->right() : data.target->left();
  overlay.markers.push_back({PixelOf(target), kTargetColor, Marker::Shape::kCross,
                             QString::fromStdString(data.target->name()), std::nullopt});
  for (const v1::Proposal& p : data.proposals) {
    if (!p.has_predicted()) continue;
    const v1::ImagePrediction& image = right_camera ? p.predicted().right() : p.predicted().left();
    overlay.markers.push_back(
        {PixelOf(image.pixel()), AlgorithmColor(p.algorithm()), Marker::Shape::kDot,
         QString::fromStdString(p.algorithm()) + (p.status() == "stale" ? " (stale)" : ""),
         CovarianceOf(image.covariance_px2())});
  }
  return overlay;
}

void DrawPanel(QPainter& painter, const QRectF& area, const QImage& display,
               const ViewTransform& view, const PanelOverlay& overlay) {
  painter.save();
  painter.setClipRect(area);
  painter.fillRect(area, QColor(30, 30, 30));
  painter.translate(area.topLeft());
  if (!display.isNull()) {
    // The image's pixel grid: pixel (i, j) covers [i - 0.5, i + 0.5) x [j - 0.5, j + 0.5).
    const QRectF target(view.ToPanel({-0.5, -0.5}),
                        view.ToPanel({display.width() - 0.5, display.height() - 0.5}));
    painter.setRenderHint(QPainter::SmoothPixmapTransform, view.zoom < 2);
    painter.drawImage(target, display);
  }
  painter.setRenderHint(QPainter::Antialiasing, true);
  if (overlay.curve.size() >= 2) {
    QPainterPath path(view.ToPanel(overlay.curve.front()));
    for (size_t i = 1; i < overlay.curve.size(); ++i) path.lineTo(view.ToPanel(overlay.curve[i]));
    painter.setPen(QPen(overlay.curve_color, 1.2, Qt::DashLine));
    painter.setBrush(Qt::NoBrush);
    painter.drawPath(path);
  }
  for (const Marker& m : overlay.markers) {
    const QPointF c = view.ToPanel(m.uv);
    if (m.covariance_px2) {
      const Ellipse e = EllipseOf(*m.covariance_px2);
      painter.save();
      painter.translate(c);
      painter.rotate(e.angle * 180 / M_PI);
      painter.setPen(QPen(m.color, 1.5));
      painter.setBrush(Qt::NoBrush);
      painter.drawEllipse(QPointF(0, 0), std::max(e.major_px * view.zoom, 0.5),
                          std::max(e.minor_px * view.zoom, 0.5));
      painter.restore();
    }
    painter.setPen(QPen(m.color, 2));
    switch (m.shape) {
      case Marker::Shape::kCross:
        painter.drawLine(c + QPointF(-9, 0), c + QPointF(-3, 0));
        painter.drawLine(c + QPointF(3, 0), c + QPointF(9, 0));
        painter.drawLine(c + QPointF(0, -9), c + QPointF(0, -3));
        painter.drawLine(c + QPointF(0, 3), c + QPointF(0, 9));
        break;
      case Marker::Shape::kDot:
        painter.setBrush(m.color);
        painter.setPen(Qt::NoPen);
        painter.drawEllipse(c, 3.0, 3.0);
        painter.setBrush(Qt::NoBrush);
        break;
      case Marker::Shape::kRing:
        painter.setBrush(Qt::NoBrush);
        painter.drawEllipse(c, 6.0, 6.0);
        break;
    }
  }
  if (overlay.labels) {
    // Labels in a column at the top right, each tied to its marker by colour: they never cover
    // the markers, which often sit within a pixel of each other.
    const QFontMetricsF metrics(painter.font());
    double y = 2 * metrics.height() + 8;  // below the caption
    for (const Marker& m : overlay.markers) {
      if (m.label.isEmpty()) continue;
      const double w = metrics.horizontalAdvance(m.label) + 10;
      DrawLabel(painter, QPointF(area.width() - w - 4, y), m.label, m.color);
      y += metrics.height() + 2;
    }
  }
  if (!overlay.caption.isEmpty()) {
    const QFontMetricsF metrics(painter.font());
    DrawLabel(painter, QPointF(4, metrics.height() + 4), overlay.caption, Qt::white);
  }
  painter.restore();
}

void DrawProposalTable(QPainter& painter, const QRectF& area,
                       const std::vector<v1::Proposal>& proposals) {
  std::vector<QStringList> rows;
  std::vector<QColor> colors;
  for (const v1::Proposal& p : proposals) {
    rows.push_back({QString::fromStdString(p.algorithm()), QString::number(p.id()),
                    QString::fromStdString(p.status()),
                    p.q_rad_size() ? Fixed(p.predicted_residual_mm(), 2) : QString("-"),
                    QString::number(p.online_samples()),
                    p.q_rad_size() ? Joints(p) : QString::fromStdString(p.note())});
    colors.push_back(AlgorithmColor(p.algorithm()));
  }
  DrawTable(painter, area,
            {"algorithm", "id", "status", "pred. (mm)", "online", "joint command (rad) / note"},
            rows, {0.14, 0.06, 0.1, 0.13, 0.08, 0.49}, colors);
}

void DrawResidualChart(QPainter& painter, const QRectF& area, const std::vector<v1::Plan>& plans) {
  painter.save();
  painter.setRenderHint(QPainter::Antialiasing, true);
  const QFontMetricsF metrics(painter.font());
  const QRectF plot = area.adjusted(metrics.horizontalAdvance("00.00") + 8, metrics.height() * 2,
                                    -8, -metrics.height() - 8);
  painter.setPen(kInk);
  painter.drawText(QPointF(area.left(), area.top() + metrics.ascent()),
                   "residual (mm) over sols: achieved (filled), predicted (hollow)");
  std::vector<const v1::Plan*> moves;
  for (const v1::Plan& p : plans) {
    if (p.kind() == "move") moves.push_back(&p);
  }
  int64_t sol_min = 0, sol_max = 1;
  double y_max = 1;
  if (!moves.empty()) {
    sol_min = sol_max = moves.front()->sol();
    for (const v1::Plan* p : moves) {
      sol_min = std::min(sol_min, p->sol());
      sol_max = std::max(sol_max, p->sol());
      y_max = std::max({y_max, p->achieved_mm(), p->predicted_residual_mm()});
    }
  }
  y_max *= 1.15;
  const auto to_point = [&](double sol, double mm) {
    // Half a sol of margin each side: the first and last points are not on the frame.
    return QPointF(plot.left() + (sol - static_cast<double>(sol_min) + 0.5) /
                                     static_cast<double>(sol_max - sol_min + 1) * plot.width(),
                   plot.bottom() - mm / y_max * plot.height());
  };
  painter.setPen(kGrid);
  painter.drawRect(plot);
  painter.setPen(kInk);
  for (int k = 0; k <= 4; ++k) {
    const double mm = y_max * k / 4;
    const QPointF p = to_point(static_cast<double>(sol_min), mm);
    painter.drawText(QRectF(area.left(), p.y() - 8, plot.left() - area.left() - 4, 16),
                     Qt::AlignRight | Qt::AlignVCenter, Fixed(mm, 2));
  }
  for (int64_t sol = sol_min; sol <= sol_max; ++sol) {
    if (sol_max - sol_min > 12 && (sol - sol_min) % ((sol_max - sol_min) / 6) != 0) continue;
    const QPointF p = to_point(static_cast<double>(sol), 0);
    painter.drawText(QRectF(p.x() - 20, plot.bottom() + 2, 40, metrics.height()), Qt::AlignHCenter,
                     QString::number(sol));
  }
  std::map<std::string, std::vector<const v1::Plan*>> by_algorithm;
  for (const v1::Plan* p : moves) by_algorithm[p->algorithm()].push_back(p);
  double legend_x = plot.left() + 6;
  for (const auto& [name, list] : by_algorithm) {
    const QColor color = AlgorithmColor(name);
    QPainterPath line;
    for (const v1::Plan* p : list) {
      if (p->predicted_residual_mm() >= 0) {
        painter.setPen(QPen(color, 1.5));
        painter.setBrush(Qt::NoBrush);
        painter.drawEllipse(to_point(static_cast<double>(p->sol()), p->predicted_residual_mm()),
                            4.0, 4.0);
      }
      if (p->achieved_mm() >= 0) {
        const QPointF at = to_point(static_cast<double>(p->sol()), p->achieved_mm());
        if (line.elementCount() == 0)
          line.moveTo(at);
        else
          line.lineTo(at);
        painter.setPen(Qt::NoPen);
        painter.setBrush(color);
        painter.drawEllipse(at, 4.0, 4.0);
      }
    }
    painter.setPen(QPen(color, 1.2));
    painter.setBrush(Qt::NoBrush);
    painter.drawPath(line);
    painter.setPen(color);
    painter.drawText(QPointF(legend_x, plot.top() + metrics.ascent() + 2),
                     QString::fromStdString(name));
    legend_x += metrics.horizontalAdvance(QString::fromStdString(name)) + 14;
  }
  if (moves.empty()) {
    painter.setPen(kInk);
    painter.drawText(plot, Qt::AlignCenter, "no arm move has been executed yet");
  }
  painter.restore();
}

void DrawModelChart(QPainter& painter, const QRectF& area, const v1::GroundStatus& status,
                    const std::vector<v1::ModelResiduals>& residuals) {
  painter.save();
  painter.setRenderHint(QPainter::Antialiasing, true);
  const QFontMetricsF metrics(painter.font());
  painter.setPen(kInk);
  painter.drawText(QPointF(area.left(), area.top() + metrics.ascent()),
                   QString("calibration residual of each sample per model (%1 samples; "
                           "dashed: the fit's RMS; dark ring: down-weighted)")
                       .arg(status.samples()));
  // One scale per unit: px and mm models are not compared.
  std::map<std::string, double> y_max;
  size_t n_max = 1;
  for (const v1::ModelResiduals& m : residuals) {
    double& top = y_max[m.model().residual_unit()];
    top = std::max(top, m.model().residual_after());
    for (const v1::SampleResidual& r : m.samples()) top = std::max(top, r.residual());
    n_max = std::max(n_max, static_cast<size_t>(m.samples_size()));
  }
  const double label_w = metrics.horizontalAdvance("0000.000 px ") + 4;
  const double text_w = metrics.horizontalAdvance("0000.000 → 0000.000 px  ");
  const double strip_w = area.width() - label_w - text_w;
  double y = area.top() + metrics.height() + 8;
  // Every model gets a row (two lines of text at least), three lines' height when there is room.
  const double room = area.bottom() - metrics.height() - y;
  const double row = std::clamp(room / static_cast<double>(std::max<size_t>(residuals.size(), 1)),
                                metrics.height() * 2.2, metrics.height() * 3.0);
  for (const v1::ModelResiduals& m : residuals) {
    if (y + row > area.bottom()) break;  // an area too small for every model
    const v1::Model& model = m.model();
    const QColor color = AlgorithmColor(model.algorithm());
    const QRectF strip(area.left() + label_w, y + 3, strip_w, row - 6);
    const QString unit = QString::fromStdString(model.residual_unit());
    const double top = y_max[model.residual_unit()] * 1.1;
    // The name, and under it the strip's full scale.
    painter.setPen(color);
    painter.drawText(QRectF(area.left(), y, label_w, row / 2), Qt::AlignBottom,
                     QString::fromStdString(model.algorithm()));
    painter.setPen(kInk);
    painter.drawText(QRectF(area.left(), y + row / 2, label_w, row / 2), Qt::AlignTop,
                     Fixed(top, 3) + " " + unit);
    painter.setPen(kGrid);
    painter.setBrush(Qt::NoBrush);
    painter.drawRect(strip);
    const auto to_y = [&](double value) {
      return strip.bottom() - (top > 0 ? value / top : 0) * strip.height();
    };
    // The fit's RMS, then each sample by arrival (the same x for sample k in every row).
    painter.setPen(QPen(color, 1.0, Qt::DashLine));
    painter.drawLine(QPointF(strip.left(), to_y(model.residual_after())),
                     QPointF(strip.right(), to_y(model.residual_after())));
    const double step = strip.width() / static_cast<double>(n_max);
    for (int k = 0; k < m.samples_size(); ++k) {
      const v1::SampleResidual& r = m.samples(k);
      const QPointF at(strip.left() + (k + 0.5) * step, to_y(r.residual()));
      painter.setPen(Qt::NoPen);
      painter.setBrush(color);
      painter.drawEllipse(at, 2.5, 2.5);
      if (r.downweighted()) {
        painter.setPen(QPen(kDownweightedColor, 1.5));
        painter.setBrush(Qt::NoBrush);
        painter.drawEllipse(at, 5.5, 5.5);
      }
    }
    if (m.samples_size() == 0) {
      painter.setPen(kInk);
      painter.drawText(strip, Qt::AlignCenter, "no per-sample residuals");
    }
    painter.setPen(kInk);
    painter.drawText(
        QRectF(strip.right() + 6, y, text_w, row), Qt::AlignVCenter,
        Fixed(model.residual_before(), 3) + " → " + Fixed(model.residual_after(), 3) + " " + unit);
    y += row;
  }
  if (residuals.empty()) {
    painter.drawText(area, Qt::AlignCenter, "no model has been fitted yet");
  } else {
    painter.setPen(kInk);
    painter.drawText(
        QRectF(area.left() + label_w, y, strip_w, metrics.height()),
        Qt::AlignHCenter | Qt::AlignTop,
        QString("sample 1 … %1, in arrival order; right: RMS before → after the fit").arg(n_max));
  }
  painter.restore();
}

void DrawTimelineTable(QPainter& painter, const QRectF& area, const std::vector<v1::Plan>& plans,
                       int64_t target_id) {
  std::vector<QStringList> rows;
  std::vector<QColor> colors;
  for (const v1::Plan& p : plans) {
    if (target_id != 0 && p.target_id() != target_id) continue;
    rows.push_back({QString::number(p.sol()), QString::fromStdString(p.plan_id()),
                    QString::fromStdString(p.algorithm()), QString::fromStdString(p.state()),
                    Mm(p.predicted_residual_mm()), Mm(p.achieved_mm()),
                    Mm(p.predicted_px()) + " / " + Mm(p.achieved_px()),
                    QString::fromStdString(
                        p.approved_by() + ": " + p.reason() +
                        (p.rover_reason().empty() ? "" : " / rover: " + p.rover_reason()))});
    colors.push_back(kInk);
  }
  DrawTable(painter, area,
            {"sol", "plan", "algorithm", "state", "pred. (mm)", "ach. (mm)", "pred. / ach. (px)",
             "approved by: reason"},
            rows, {0.05, 0.17, 0.1, 0.09, 0.1, 0.1, 0.14, 0.25}, colors);
}

void DrawSheet(QPainter& painter, const QRectF& page, const ReviewData& data) {
  painter.fillRect(page, Qt::white);
  const double margin = page.width() * 0.025;
  const QRectF inner = page.adjusted(margin, margin, -margin, -margin);
  QFont title_font = painter.font();
  title_font.setPointSizeF(title_font.pointSizeF() * 1.5);
  title_font.setBold(true);
  painter.save();
  painter.setFont(title_font);
  painter.setPen(kInk);
  QString title = "vgm review";
  if (data.target) {
    title += QString(" — target '%1' (id %2), designated by %3")
                 .arg(QString::fromStdString(data.target->name()))
                 .arg(data.target->id())
                 .arg(QString::fromStdString(data.target->designated_by()));
  }
  const double title_h = QFontMetricsF(title_font).height() * 1.4;
  painter.drawText(QRectF(inner.left(), inner.top(), inner.width(), title_h), Qt::AlignVCenter,
                   title);
  painter.restore();
  QString subtitle = QString("rover sol %1 · %2 images · %3 calibration samples")
                         .arg(data.status.rover_sol())
                         .arg(data.status.images())
                         .arg(data.status.samples());
  if (data.target) {
    subtitle +=
        QString(" · left (%1, %2) right (%3, %4) px · flight triangulation (%5, %6, %7) m")
            .arg(Fixed(data.target->left().u(), 2), Fixed(data.target->left().v(), 2),
                 Fixed(data.target->right().u(), 2), Fixed(data.target->right().v(), 2))
            .arg(data.target->p_rover_size() == 3 ? Fixed(data.target->p_rover(0), 3) : "-")
            .arg(data.target->p_rover_size() == 3 ? Fixed(data.target->p_rover(1), 3) : "-")
            .arg(data.target->p_rover_size() == 3 ? Fixed(data.target->p_rover(2), 3) : "-");
  }
  painter.setPen(kInk);
  const double line = QFontMetricsF(painter.font()).height();
  painter.drawText(QPointF(inner.left(), inner.top() + title_h + line * 0.8), subtitle);
  double y = inner.top() + title_h + line * 1.6;

  // Row 1: both images, then a close-up of each around the target (the ellipses are a few
  // pixels across: at full-image scale they would be dots).
  const double images_h = inner.height() * 0.42;
  const double closeup = images_h / 2 - 4;
  const double image_w = (inner.width() - closeup - 24) / 2;
  const PanelOverlay overlays[2] = {OverlayFor(data, false), OverlayFor(data, true)};
  for (int k = 0; k < 2; ++k) {
    const QRectF area(inner.left() + k * (image_w + 8), y, image_w, images_h);
    const ImageCache::Entry* entry = nullptr;
    if (data.pair) entry = k == 0 ? &data.pair->left : &data.pair->right;
    const QImage display = entry ? entry->display : QImage();
    DrawPanel(painter, area, display, ViewTransform::Fit(display.size(), area.size()), overlays[k]);
    if (data.target && entry) {
      const QRectF zoom_area(inner.right() - closeup, y + k * (closeup + 8), closeup, closeup);
      const v1::Pixel& t = k == 0 ? data.target->left() : data.target->right();
      ViewTransform view;
      view.zoom = closeup / 24.0;  // 24 image pixels across
      view.origin = QPointF(t.u() - 12, t.v() - 12);
      PanelOverlay close = overlays[k];
      close.labels = false;  // the big panel's labels name the colours
      close.caption = QString(k == 0 ? "left" : "right") + " ×" + Fixed(view.zoom, 1);
      DrawPanel(painter, zoom_area, display, view, close);
    }
  }
  y += images_h + line;

  // Row 2: the proposals, the residual chart.
  const double row2_h = inner.height() * 0.22;
  DrawProposalTable(painter, QRectF(inner.left(), y, inner.width() * 0.6 - 8, row2_h),
                    data.proposals);
  // The sheet is one target's: its chart shows that target's moves, as its timeline does.
  std::vector<v1::Plan> target_plans;
  for (const v1::Plan& p : data.plans) {
    if (!data.target || p.target_id() == data.target->id()) target_plans.push_back(p);
  }
  DrawResidualChart(painter,
                    QRectF(inner.left() + inner.width() * 0.6, y, inner.width() * 0.4, row2_h),
                    target_plans);
  y += row2_h + line;

  // Row 3: the target's timeline.
  painter.setPen(kInk);
  painter.drawText(QPointF(inner.left(), y + line * 0.8), "timeline of this target");
  y += line * 1.2;
  DrawTimelineTable(painter, QRectF(inner.left(), y, inner.width(), inner.bottom() - y), data.plans,
                    data.target ? data.target->id() : 0);
}

bool WriteSheet(const ReviewData& data, const QString& path, QString* error) {
  const QString suffix = QFileInfo(path).suffix().toLower();
  if (suffix == "pdf") {
    QPdfWriter writer(path);
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageOrientation(QPageLayout::Landscape);
    writer.setResolution(150);
    writer.setTitle("vgm review sheet");
    QPainter painter;
    if (!painter.begin(&writer)) {
      *error = "cannot write " + path;
      return false;
    }
    DrawSheet(painter, QRectF(0, 0, writer.width(), writer.height()), data);
    painter.end();
    return true;
  }
  if (suffix != "png") {
    *error = path + ": the sheet is written as .png or .pdf";
    return false;
  }
  QImage image(1754, 1240, QImage::Format_RGB32);  // A4 landscape, 150 dpi
  image.setDotsPerMeterX(5906);
  image.setDotsPerMeterY(5906);
  {
    QPainter painter(&image);
    DrawSheet(painter, QRectF(0, 0, image.width(), image.height()), data);
  }
  if (!image.save(path, "PNG")) {
    *error = "cannot write " + path;
    return false;
  }
  return true;
}

}  // namespace vgm::review
