#include "vgm/review/image_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <cmath>

namespace vgm::review {

ImageView::ImageView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setMinimumSize(200, 150);
  setCursor(Qt::CrossCursor);
}

void ImageView::SetImage(const QImage& display, const QImage& raw) {
  const bool resized = display.size() != display_.size();
  display_ = display;
  raw_ = raw;
  if (resized || !fitted_) FitToWindow();
  update();
}

void ImageView::SetOverlay(PanelOverlay overlay) {
  overlay_ = std::move(overlay);
  update();
}

void ImageView::SetHandle(std::optional<QPointF> uv) {
  handle_ = uv;
  update();
}

void ImageView::SetView(const ViewTransform& view) {
  view_ = view;
  fitted_ = true;
  update();
}

void ImageView::FitToWindow() {
  view_ = ViewTransform::Fit(display_.size(), size());
  fitted_ = false;
  update();
}

int ImageView::RawValue(const QPointF& uv) const {
  const int x = static_cast<int>(std::floor(uv.x() + 0.5));
  const int y = static_cast<int>(std::floor(uv.y() + 0.5));
  if (raw_.isNull() || x < 0 || y < 0 || x >= raw_.width() || y >= raw_.height()) return -1;
  if (raw_.format() == QImage::Format_Grayscale16) {
    return reinterpret_cast<const quint16*>(raw_.constScanLine(y))[x];
  }
  return raw_.constScanLine(y)[x];
}

void ImageView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  PanelOverlay overlay = overlay_;
  if (handle_) {
    overlay.markers.push_back({*handle_, QColor(255, 200, 0), Marker::Shape::kRing, "", {}});
  }
  DrawPanel(painter, rect(), display_, view_, overlay);
}

void ImageView::wheelEvent(QWheelEvent* event) {
  const double steps = event->angleDelta().y() / 120.0;
  view_ = view_.ZoomedAbout(event->position(), std::pow(1.25, steps));
  fitted_ = true;
  update();
}

void ImageView::mousePressEvent(QMouseEvent* event) {
  drag_start_ = event->position();
  drag_view_ = view_;
  if (event->button() == Qt::RightButton || event->button() == Qt::MiddleButton) {
    drag_ = Drag::kPan;
  } else if (event->button() == Qt::LeftButton && handle_ &&
             QLineF(ToWidget(*handle_), event->position()).length() <= 8) {
    drag_ = Drag::kHandle;
  } else {
    drag_ = Drag::kNone;
  }
}

void ImageView::mouseMoveEvent(QMouseEvent* event) {
  const QPointF uv = ToImage(event->position());
  emit CursorMoved(uv, RawValue(uv));
  if (drag_ == Drag::kPan) {
    const QPointF delta = (event->position() - drag_start_) / view_.zoom;
    view_.origin = drag_view_.origin - delta;
    fitted_ = true;
    update();
  } else if (drag_ == Drag::kHandle) {
    handle_ = uv;
    update();
  }
}

void ImageView::mouseReleaseEvent(QMouseEvent* event) {
  const Drag drag = drag_;
  drag_ = Drag::kNone;
  if (drag == Drag::kHandle) {
    handle_ = ToImage(event->position());
    emit HandleMoved(*handle_);
    update();
  } else if (drag == Drag::kNone && event->button() == Qt::LeftButton) {
    emit Clicked(ToImage(event->position()));
  }
}

void ImageView::resizeEvent(QResizeEvent*) {
  if (!fitted_) FitToWindow();
}

}  // namespace vgm::review
