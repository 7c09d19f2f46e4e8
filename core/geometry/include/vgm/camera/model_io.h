// Reading and writing the JPL .cahv / .cahvor / .cahvore text format (docs/interfaces.md §2).
#pragma once

#include <string>

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"

namespace vgm {

// Parses the text of a model file; `source` names it in error messages ("file:line: key ...").
// A and O must be unit to 1e-6 and are then normalised to full precision. A file without a
// Dimensions line (the older T/P spelling as Vision Workbench writes it) is read with a 0 x 0
// size: it projects, and whatever needs the size refuses it through RequireImageSize.
StatusOr<CameraModel> ParseCameraModel(const std::string& text, const std::string& source);
StatusOr<CameraModel> ReadCameraModel(const std::string& path);

// Ok when the model knows its image size; else "SOURCE: no 'Dimensions' line: the image size is
// needed to USE".
Status RequireImageSize(const CameraModel& model, const std::string& source,
                        const std::string& use);

// The canonical form: Dimensions (omitted when unknown), Model, C, A, H, V[, O, R[, E]] at full
// (round-trip) precision, then JPL's informational Hs/Hc/Vs/Vc/Theta lines. CAHVORE types 1 and 2
// are written as the equivalent general model (linearity 1 or 0): the same projection, and the only
// CAHVORE spelling mrcal reads.
std::string FormatCameraModel(const CameraModel& model);
Status WriteCameraModel(const CameraModel& model, const std::string& path);

}  // namespace vgm
