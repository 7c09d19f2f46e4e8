// vgm against mrcal (an independent implementation) where they must agree: CAHV, CAHVOR and
// CAHVORE with E = 0. The reference JSON comes from mrcal_reference.py (a ctest fixture).
#include <gtest/gtest.h>

#include <cstdlib>
#include <nlohmann/json.hpp>

#include "test_models.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/mrcal_convert.h"
#include "vgm/camera/projection.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

nlohmann::json LoadReference() {
  const char* path = std::getenv("VGM_MRCAL_REFERENCE");
  if (path == nullptr) {
    ADD_FAILURE() << "VGM_MRCAL_REFERENCE is not set (run through ctest)";
    return {};
  }
  const auto text = ReadFile(path);
  if (!text) {
    ADD_FAILURE() << "cannot read " << path;
    return {};
  }
  return nlohmann::json::parse(*text);
}

MrcalCamera CameraFrom(const nlohmann::json& m) {
  MrcalCamera camera;
  camera.lensmodel = m["lensmodel"].get<std::string>();
  camera.intrinsics = m["intrinsics"].get<std::vector<double>>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.R_RoverCam(r, c) = m["R_RoverCam"][r][c].get<double>();
    camera.p_RoverCam[r] = m["p_RoverCam"][r].get<double>();
  }
  camera.width = m["imagersize"][0].get<int>();
  camera.height = m["imagersize"][1].get<int>();
  return camera;
}

Eigen::Vector3d PointAt(const nlohmann::json& m, size_t i) {
  const auto& p = m["points_rover"][i];
  return {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
}

Eigen::Vector2d PixelAt(const nlohmann::json& m, const char* key, size_t i) {
  return {m[key][i][0].get<double>(), m[key][i][1].get<double>()};
}

bool HasPupilMotion(const CameraModel& model) {
  return model.kind == CameraModelKind::kCahvore && model.e.norm() > 0;
}

TEST(MrcalCrossCheck, ProjectionAgreesWhereEIsZero) {
  const auto reference = LoadReference();
  int compared = 0;
  for (const auto& m : reference["models"]) {
    SCOPED_TRACE(m["file"].get<std::string>());
    const CameraModel model = ReadCameraModel(testing::SourcePath(m["file"])).value();
    if (HasPupilMotion(model)) continue;
    double worst = 0;
    for (size_t i = 0; i < m["uv"].size(); ++i) {
      const Eigen::Vector3d p = PointAt(m, i);
      const Eigen::Vector2d expected = PixelAt(m, "uv", i);
      const auto uv = ProjectToPixel(model, p);
      ASSERT_TRUE(uv.ok()) << uv.status().message();
      worst = std::max(worst, (*uv - expected).norm());
      ++compared;
    }
    // mrcal stores the pose as a rotation vector and rounds the file's 10-digit axes onto a
    // rotation; that moves pixels by ~1e-6 px, far below any calibration's noise.
    EXPECT_LE(worst, 1e-5) << "worst |vgm - mrcal| (px)";
    RecordProperty(m["file"].get<std::string>() + "_worst_px", FormatDouble(worst));
  }
  EXPECT_GE(compared, 2000);
}

TEST(MrcalCrossCheck, ReadsVgmWrittenFilesUnchanged) {
  // mrcal reading vgm's rewrite of each file (every one parses: mrcal_reference.py asserts the
  // same lens model) projects as vgm does.
  const auto reference = LoadReference();
  for (const auto& m : reference["models"]) {
    SCOPED_TRACE(m["file"].get<std::string>());
    const CameraModel model = ReadCameraModel(testing::SourcePath(m["file"])).value();
    if (HasPupilMotion(model)) continue;
    double worst = 0;
    for (size_t i = 0; i < m["uv"].size(); ++i) {
      const Eigen::Vector2d theirs = PixelAt(m, "uv_rewritten", i);
      worst = std::max(worst, (ProjectToPixel(model, PointAt(m, i)).value() - theirs).norm());
    }
    EXPECT_LE(worst, 1e-5);
  }
}

TEST(MrcalConvert, ToMrcalMatchesMrcalsOwnReading) {
  const auto reference = LoadReference();
  for (const auto& m : reference["models"]) {
    SCOPED_TRACE(m["file"].get<std::string>());
    const CameraModel model = ReadCameraModel(testing::SourcePath(m["file"])).value();
    const auto ours = ToMrcal(model);
    const MrcalCamera theirs = CameraFrom(m);
    if (!ours.ok()) {
      // Only a model with skew may be refused; mrcal silently drops the skew.
      EXPECT_NE(ours.status().message().find("skew"), std::string::npos);
      continue;
    }
    EXPECT_EQ(ours->lensmodel, theirs.lensmodel);
    ASSERT_EQ(ours->intrinsics.size(), theirs.intrinsics.size());
    for (size_t k = 0; k < theirs.intrinsics.size(); ++k) {
      EXPECT_NEAR(ours->intrinsics[k], theirs.intrinsics[k],
                  1e-8 * std::max(1.0, std::abs(theirs.intrinsics[k])))
          << "intrinsic " << k;
    }
    EXPECT_LE((ours->R_RoverCam - theirs.R_RoverCam).norm(), 1e-9);
    // mrcal keeps the pose as rt_cam_ref; inverting it back costs ~1e-10 m.
    EXPECT_LE((ours->p_RoverCam - theirs.p_RoverCam).norm(), 1e-9);
  }
}

TEST(MrcalConvert, FromMrcalProjectsAsMrcalDoes) {
  const auto reference = LoadReference();
  for (const auto& m : reference["models"]) {
    SCOPED_TRACE(m["file"].get<std::string>());
    const auto model = FromMrcal(CameraFrom(m));
    ASSERT_TRUE(model.ok()) << model.status().message();
    if (HasPupilMotion(*model)) continue;
    double worst = 0;
    for (size_t i = 0; i < m["uv"].size(); ++i) {
      const Eigen::Vector3d p = PointAt(m, i);
      const Eigen::Vector2d expected = PixelAt(m, "uv", i);
      worst = std::max(worst, (ProjectToPixel(*model, p).value() - expected).norm());
    }
    // The same parameters on both sides: only rounding remains.
    EXPECT_LE(worst, 1e-8);
  }
}

TEST(MrcalConvert, RoundTripsAModel) {
  for (const CameraModel& model :
       {testing::TestbedLeft(), testing::TestbedCahvor(), testing::TestbedCahv()}) {
    const auto camera = ToMrcal(model);
    ASSERT_TRUE(camera.ok()) << camera.status().message();
    const auto again = FromMrcal(*camera);
    ASSERT_TRUE(again.ok());
    const Eigen::Vector3d p = model.c + 1.2 * model.a + Eigen::Vector3d(0.1, -0.2, 0.05);
    EXPECT_LE((ProjectToPixel(model, p).value() - ProjectToPixel(*again, p).value()).norm(), 1e-9);
  }
}

TEST(MrcalConvert, RefusesWhatMrcalCannotHold) {
  CameraModel skewed = testing::TestbedLeft();
  skewed.v += 5.0 * (skewed.h - skewed.Hc() * skewed.a) / skewed.Hs();
  const auto out = ToMrcal(skewed);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("skew"), std::string::npos);
  MrcalCamera camera;
  camera.lensmodel = "LENSMODEL_OPENCV8";
  EXPECT_FALSE(FromMrcal(camera).ok());
  camera.lensmodel = "LENSMODEL_CAHVOR";
  camera.intrinsics = {1, 2, 3};
  EXPECT_FALSE(FromMrcal(camera).ok());
}

}  // namespace
}  // namespace vgm
