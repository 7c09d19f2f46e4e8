// The review client's drawing, one renderer for the window and the offscreen sheet: an image
// panel with its overlays (the target, the epipolar curve and match, each proposal's predicted
// fiducial with its 1-sigma ellipse), the proposal table, the residual chart and the timeline.
//
// Pixels follow docs/conventions.md: (u, v) = (column, row), (0, 0) the centre of the top-left
// pixel, so the pixel grid's edges are at half-integers.
#pragma once

#include <Eigen/Core>
#include <QColor>
#include <QImage>
#include <QPainter>
#include <QPointF>
#include <QString>
#include <optional>
#include <vector>

#include "vgm/review/review_data.h"

namespace vgm::review {

// Image pixel (u, v) <-> point on the panel: `zoom` panel pixels per image pixel, `origin` the
// image point (u, v) drawn at the panel's top-left corner.
struct ViewTransform {
  double zoom = 1;
  QPointF origin{-0.5, -0.5};  // the top-left pixel's outer corner
  QPointF ToPanel(const QPointF& uv) const {
    return {(uv.x() - origin.x()) * zoom, (uv.y() - origin.y()) * zoom};
  }
  QPointF ToImage(const QPointF& panel) const {
    return {panel.x() / zoom + origin.x(), panel.y() / zoom + origin.y()};
  }
  // The whole image centred in a panel of `size`.
  static ViewTransform Fit(QSize image, QSizeF panel);
  // Zoom about the panel point `anchor` (it stays over the same image point).
  ViewTransform ZoomedAbout(const QPointF& anchor, double factor) const;
};

struct Marker {
  enum class Shape { kCross, kDot, kRing };
  QPointF uv;
  QColor color;
  Shape shape = Shape::kCross;
  QString label;
  std::optional<Eigen::Matrix2d> covariance_px2;  // drawn as its 1-sigma ellipse
};

struct PanelOverlay {
  std::vector<Marker> markers;
  std::vector<QPointF> curve;  // the epipolar curve
  QColor curve_color{255, 200, 0};
  QString caption;  // top-left: which image, sol, plan and pose
  bool labels = true;
};

// The colour of an algorithm's overlay, the same in every view.
QColor AlgorithmColor(const std::string& algorithm);
// The ring around a calibration sample the fit down-weighted (near black, unlike any
// algorithm's colour).
inline const QColor kDownweightedColor(40, 0, 60);

// The overlay of one camera's image: the target's pixel, and each proposal's predicted fiducial
// with its ellipse (proposals without a joint command have none).
PanelOverlay OverlayFor(const ReviewData& data, bool right_camera);

void DrawPanel(QPainter& painter, const QRectF& area, const QImage& display,
               const ViewTransform& view, const PanelOverlay& overlay);

// A table of the target's proposals: algorithm, status, predicted residual, joint command, note.
void DrawProposalTable(QPainter& painter, const QRectF& area,
                       const std::vector<v1::Proposal>& proposals);
// Achieved residual (mm) over sols per algorithm (filled) with the prediction (hollow).
void DrawResidualChart(QPainter& painter, const QRectF& area, const std::vector<v1::Plan>& plans);
// Each current model's residual at every calibration sample (a strip per model, samples in
// arrival order so a column is one sample), the fit's RMS, and its RMS before and after the fit.
void DrawModelChart(QPainter& painter, const QRectF& area, const v1::GroundStatus& status,
                    const std::vector<v1::ModelResiduals>& residuals);
// The plans (of one target when target_id != 0): sol, plan, state, predicted and achieved.
void DrawTimelineTable(QPainter& painter, const QRectF& area, const std::vector<v1::Plan>& plans,
                       int64_t target_id);

// The planning meeting's page: both images with the overlays, a close-up around the target,
// the proposal table and the target's timeline. `page` in device pixels.
void DrawSheet(QPainter& painter, const QRectF& page, const ReviewData& data);

// Writes the sheet to a .png (at 150 dpi on A4 landscape) or a .pdf; false with a reason.
bool WriteSheet(const ReviewData& data, const QString& path, QString* error);

}  // namespace vgm::review
