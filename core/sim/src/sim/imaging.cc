#include "vgm/sim/imaging.h"

#include "vgm/camera/projection.h"
#include "vgm/imaging/detect.h"
#include "vgm/io/text.h"

namespace vgm {

StatusOr<ImagedSample> ObserveByImaging(const SimulatedTruth& truth, const Execution& execution,
                                        std::mt19937_64& rng, double margin_px,
                                        const ImagingOptions& options, const std::string& stem) {
  const NominalSystem& nominal = truth.nominal();
  const DhChain true_chain(truth.truth().arm);
  const Eigen::Isometry3d X_RoverPlate = PlatePose(true_chain, execution.q_link);
  // The kinematic prediction: the nominal arm at the reported joints, the nominal cameras.
  const Eigen::Vector3d p_predicted = DhChain(nominal.arm).ToolPosition(execution.q_reported);
  const CameraModel* true_cameras[2] = {&truth.truth().left, &truth.truth().right};
  const CameraModel* nominal_cameras[2] = {&nominal.left, &nominal.right};
  const char* names[2] = {"left", "right"};
  if (!options.image_dir.empty()) VGM_RETURN_IF_ERROR(MakeDirectories(options.image_dir));

  // The true arm's links where they are: drawn, and the sun's casters.
  const std::vector<SolidBox> links =
      ArmLinkBoxes(true_chain, execution.q_link, options.link_width, options.link_width);
  std::optional<Sun> sun = options.sun;
  bool link_shadow_crosses = false;
  if (sun) {
    sun->casters_Rover = links;
    const double shaded = ShadedShare(*sun, X_RoverPlate, kFiducialSide);
    link_shadow_crosses = shaded > 0 && shaded < 1;
  }

  ImagedSample out;
  out.sample.q = execution.q_reported;
  out.sample.approach = execution.approach;
  Eigen::Vector2d* uv[2] = {&out.sample.uv_left, &out.sample.uv_right};
  for (int k = 0; k < 2; ++k) {
    const std::string where = std::string("the ") + names[k] + " image";
    auto predicted = ProjectToPixel(*nominal_cameras[k], p_predicted);
    if (!predicted.ok()) return predicted.status().WithContext("predicting " + where);
    std::string reason;
    bool found = false;
    double hidden_by_links = 0;  // the plate's share the links hide in this view (every take's)
    out.link_shadowed += link_shadow_crosses;
    for (int take = 0; take < options.max_takes && !found; ++take) {
      RenderOptions conditions = RandomConditions(rng, options.conditions);
      conditions.links_Rover = links;
      if (sun) {
        conditions.shadow = false;
        conditions.sun = sun;
      }
      VGM_ASSIGN_OR_RETURN(Rendering rendering,
                           RenderFiducial(*true_cameras[k], X_RoverPlate, conditions));
      const CameraModel& camera = *true_cameras[k];
      hidden_by_links = rendering.links_hidden_fraction;
      if (!rendering.uv_centre || !rendering.facing || rendering.uv_centre->x() < margin_px - 0.5 ||
          rendering.uv_centre->y() < margin_px - 0.5 ||
          rendering.uv_centre->x() > camera.width - 0.5 - margin_px ||
          rendering.uv_centre->y() > camera.height - 0.5 - margin_px) {
        return NoSolution("the fiducial's face is not in " + where + " with a " +
                          FormatDouble(margin_px) + " px margin");
      }
      if (!options.image_dir.empty()) {
        VGM_RETURN_IF_ERROR(
            WritePng(options.image_dir + "/" + stem + "_" + names[k] + ".png", rendering.image));
      }
      auto detection =
          DetectFiducial(rendering.image, {predicted.value(), options.search_radius_px});
      if (!detection.ok()) {
        reason = detection.status().message();
        ++out.retakes;
        continue;
      }
      *uv[k] = detection.value().uv;
      out.error_px[k] = detection.value().uv - *rendering.uv_centre;
      found = true;
    }
    if (!found) {
      std::string refused = where + ", " + std::to_string(options.max_takes) + " takes: " + reason;
      // The arm's own links in front of the plate hide it however often it is re-imaged.
      if (hidden_by_links > 0) {
        refused += "; the arm's links hide " + FormatDouble(std::round(100 * hidden_by_links)) +
                   " % of the plate";
      }
      if (!options.leave_out_refused && hidden_by_links == 0) return NoSolution(refused);
      out.refused = refused;
      return out;
    }
  }
  return out;
}

}  // namespace vgm
