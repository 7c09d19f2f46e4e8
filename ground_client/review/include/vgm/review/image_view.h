// One camera's image on screen: zoom (wheel, about the cursor) and pan (drag with the right or
// middle button), the pixel under the cursor in (u, v), a click reported in image pixels, and
// one draggable marker (the designation's pixel in this image).
#pragma once

#include <QImage>
#include <QWidget>
#include <optional>

#include "vgm/review/render.h"

namespace vgm::review {

class ImageView : public QWidget {
  Q_OBJECT

 public:
  explicit ImageView(QWidget* parent = nullptr);

  void SetImage(const QImage& display, const QImage& raw);
  void SetOverlay(PanelOverlay overlay);
  // The draggable marker: none, or this pixel.
  void SetHandle(std::optional<QPointF> uv);
  std::optional<QPointF> handle() const { return handle_; }

  const ViewTransform& view() const { return view_; }
  void SetView(const ViewTransform& view);
  void FitToWindow();

  // Where the widget point `at` falls in the image, and back.
  QPointF ToImage(const QPointF& at) const { return view_.ToImage(at); }
  QPointF ToWidget(const QPointF& uv) const { return view_.ToPanel(uv); }
  // The raw grey value under (u, v), or -1 outside the image.
  int RawValue(const QPointF& uv) const;

 signals:
  void Clicked(QPointF uv);      // a left click away from the handle
  void HandleMoved(QPointF uv);  // the handle dropped at a new pixel
  void CursorMoved(QPointF uv, int raw_value);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  QImage display_, raw_;
  PanelOverlay overlay_;
  std::optional<QPointF> handle_;
  ViewTransform view_;
  bool fitted_ = false;  // the view follows the window until the user zooms or pans
  enum class Drag { kNone, kPan, kHandle } drag_ = Drag::kNone;
  QPointF drag_start_;
  ViewTransform drag_view_;
};

}  // namespace vgm::review
