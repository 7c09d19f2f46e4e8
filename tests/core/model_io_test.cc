#include "vgm/camera/model_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "test_models.h"
#include "vgm/camera/projection.h"

namespace vgm {
namespace {

const char* kGeneral = R"(# a general CAHVORE
Dimensions = 640 480
Model = CAHVORE3,0.375 = general      # comment after a value
C = 0.45 -0.15 -0.45
A = 0.7071067811865476 0 0.7071067811865476
H = 225.9206165891 602.1505376344 225.9206165891
V = -256.4326543622 -0 595.1368025506
O = 0.7071067811865476 0 0.7071067811865476
R = 0 -0.012 0.004
E = 0.001 0.002 0.003
Hs = 602.15
Theta = -1.5707963267948966 (-90.0 deg)
S =
 1 2 3
 4 5 6
S internal =
 7 8 9
VALID_INTRINSICS_REGION = 1 2 3 4
)";

// Replaces the first line starting with `key` (or appends `line` if key is empty).
std::string Edit(const std::string& text, const std::string& key, const std::string& line) {
  std::string out;
  size_t pos = 0;
  bool done = false;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string current = text.substr(pos, end - pos);
    if (!done && !key.empty() && current.rfind(key + " =", 0) == 0) {
      if (!line.empty()) out += line + "\n";
      done = true;
    } else {
      out += current + "\n";
    }
    pos = end + 1;
  }
  if (key.empty()) out += line + "\n";
  return out;
}

void ExpectRejected(const std::string& text, const std::string& needle) {
  const auto model = ParseCameraModel(text, "cam.cahvore");
  ASSERT_FALSE(model.ok()) << "accepted; expected an error mentioning " << needle;
  EXPECT_EQ(model.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(model.status().message().find(needle), std::string::npos)
      << "message: " << model.status().message() << "\nexpected: " << needle;
}

TEST(CameraModelRead, ParsesTheGeneralForm) {
  const auto model = ParseCameraModel(kGeneral, "cam.cahvore");
  ASSERT_TRUE(model.ok()) << model.status().message();
  EXPECT_EQ(model->kind, CameraModelKind::kCahvore);
  EXPECT_EQ(model->cahvore_type, CahvoreType::kGeneral);
  EXPECT_DOUBLE_EQ(model->linearity, 0.375);
  EXPECT_EQ(model->width, 640);
  EXPECT_EQ(model->height, 480);
  EXPECT_DOUBLE_EQ(model->e[2], 0.003);
  EXPECT_DOUBLE_EQ(model->h[1], 602.1505376344);
}

TEST(CameraModelRead, ReadsTheTestbedModels) {
  const CameraModel left = testing::TestbedLeft();
  EXPECT_EQ(KindName(left), "CAHVORE3");
  EXPECT_NEAR(left.Hs(), 602.1505376344086, 1e-6);
  EXPECT_NEAR(left.Hc(), 319.5, 1e-6);
  EXPECT_NEAR(left.Theta(), -M_PI / 2, 1e-9);
  EXPECT_NEAR(left.a.norm(), 1.0, 1e-15);
}

TEST(CameraModelRead, AcceptsTheOlderTypeAndLinearitySpelling) {
  std::string old = Edit(kGeneral, "Model", "");
  old = Edit(old, "", "T = 3");
  old = Edit(old, "", "P = 0.375");
  const auto a = ParseCameraModel(old, "old.cahvore");
  ASSERT_TRUE(a.ok()) << a.status().message();
  const auto b = ParseCameraModel(kGeneral, "new.cahvore");
  EXPECT_EQ(FormatCameraModel(*a), FormatCameraModel(*b));

  std::string fisheye = Edit(Edit(kGeneral, "Model", ""), "", "T = 2");
  const auto f = ParseCameraModel(fisheye, "fisheye.cahvore");
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(f->cahvore_type, CahvoreType::kFisheye);
  EXPECT_EQ(f->linearity, 0.0);
  const auto p = ParseCameraModel(Edit(Edit(kGeneral, "Model", ""), "", "T = 1"), "p.cahvore");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->linearity, 1.0);
  // Model and T together must agree.
  ExpectRejected(Edit(kGeneral, "", "T = 2"), "disagree with the Model line");
}

// Vision Workbench writes CAHVORE files with T/P and no Dimensions line: they project, and only
// what needs the image size refuses them.
TEST(CameraModelRead, ReadsTheOlderSpellingWithoutDimensions) {
  const std::string vw =
      Edit(Edit(Edit(Edit(kGeneral, "Model", ""), "Dimensions", ""), "", "T = 3"), "", "P = 0.375");
  const auto sizeless = ParseCameraModel(vw, "vw.cahvore");
  ASSERT_TRUE(sizeless.ok()) << sizeless.status().message();
  EXPECT_FALSE(sizeless->HasImageSize());
  const auto sized = ParseCameraModel(kGeneral, "cam.cahvore");
  ASSERT_TRUE(sized.ok());
  const Eigen::Vector3d p_Rover(1.0, -0.1, 0.3);
  const auto uv_sizeless = ProjectToPixel(*sizeless, p_Rover);
  const auto uv_sized = ProjectToPixel(*sized, p_Rover);
  ASSERT_TRUE(uv_sizeless.ok() && uv_sized.ok());
  EXPECT_EQ(*uv_sizeless, *uv_sized);

  const Status refused = RequireImageSize(*sizeless, "vw.cahvore", "check pixels");
  EXPECT_EQ(refused.code(), StatusCode::kInvalidInput);
  EXPECT_EQ(refused.message(),
            "vw.cahvore: no 'Dimensions' line: the image size is needed to check pixels");
  EXPECT_TRUE(RequireImageSize(*sized, "cam.cahvore", "check pixels").ok());
  // Written back without a size line, read back the same.
  const std::string text = FormatCameraModel(*sizeless);
  EXPECT_EQ(text.find("Dimensions"), std::string::npos);
  const auto again = ParseCameraModel(text, "again.cahvore");
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(FormatCameraModel(*again), text);
}

TEST(CameraModelRead, AcceptsModelLinesOfEveryKind) {
  const std::string cahvor =
      Edit(Edit(kGeneral, "Model", "Model = CAHVOR = perspective, distortion"), "E", "");
  const auto m = ParseCameraModel(cahvor, "x.cahvor");
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m->kind, CameraModelKind::kCahvor);
  const std::string cahv = Edit(
      Edit(Edit(Edit(kGeneral, "Model", "Model = CAHV = perspective, linear"), "E", ""), "R", ""),
      "O", "");
  const auto c = ParseCameraModel(cahv, "x.cahv");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->kind, CameraModelKind::kCahv);
  // Without a Model line the keys decide: O and R make a CAHVOR.
  const auto inferred = ParseCameraModel(Edit(Edit(kGeneral, "Model", ""), "E", ""), "x.cahvor");
  ASSERT_TRUE(inferred.ok());
  EXPECT_EQ(inferred->kind, CameraModelKind::kCahvor);
}

TEST(CameraModelRead, RejectsEachMissingRequiredKeyNamingIt) {
  for (const char* key : {"C", "A", "H", "V", "O", "R", "E"}) {
    SCOPED_TRACE(key);
    ExpectRejected(Edit(kGeneral, key, ""), std::string("cam.cahvore: missing key '") + key + "'");
  }
}

TEST(CameraModelRead, RejectsANonNumericValueWithFileLineAndKey) {
  ExpectRejected(Edit(kGeneral, "H", "H = 225.9 six 225.9"),
                 "cam.cahvore:6: key 'H': 'six' is not a number");
  ExpectRejected(Edit(kGeneral, "C", "C = 0.45 -0.15"),
                 "cam.cahvore:4: key 'C': expected 3 numbers, got 2");
  ExpectRejected(Edit(kGeneral, "C", "C = 0.45 -0.15 1 2"), "key 'C': expected 3 numbers, got 4");
  ExpectRejected(Edit(kGeneral, "C", "C = 0.45x -0.15 1"), "'0.45x' is not a number");
}

TEST(CameraModelRead, RejectsNonFiniteNumbers) {
  ExpectRejected(Edit(kGeneral, "R", "R = 0 nan 0"), "cam.cahvore:9: key 'R': 'nan' is not finite");
  ExpectRejected(Edit(kGeneral, "E", "E = 0 0 inf"), "key 'E': 'inf' is not finite");
  ExpectRejected(Edit(kGeneral, "C", "C = 1e999 0 0"), "key 'C': '1e999' is not a number");
}

TEST(CameraModelRead, RejectsADuplicateKey) {
  ExpectRejected(Edit(kGeneral, "", "C = 1 2 3"), "key 'C' given twice (first at line 4)");
}

TEST(CameraModelRead, RejectsAxesThatAreNotUnitLength) {
  ExpectRejected(Edit(kGeneral, "A", "A = 0.7072 0 0.7071"),
                 "cam.cahvore:5: key 'A': not a unit vector");
  ExpectRejected(Edit(kGeneral, "O", "O = 0.8 0 0.7"), "key 'O': not a unit vector");
  // Within 1e-6 is accepted (files print ~10 digits), and normalised.
  const auto m = ParseCameraModel(Edit(kGeneral, "A", "A = 0.7071070 0 0.7071066"), "cam");
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_NEAR(m->a.norm(), 1.0, 1e-15);
}

TEST(CameraModelRead, RejectsMalformedLinesAndModelTypes) {
  ExpectRejected(Edit(kGeneral, "", "just words"), "expected 'KEY = values', got 'just words'");
  ExpectRejected(Edit(kGeneral, "Model", "Model = CAHVORE4,1 = odd"),
                 "key 'Model': expected CAHVORE1");
  ExpectRejected(Edit(kGeneral, "Model", "Model = CAHVORE3 = general"),
                 "CAHVORE3 needs a linearity");
  ExpectRejected(Edit(kGeneral, "Model", "Model = CAHVORE3,abc = general"), "linearity 'abc'");
  ExpectRejected(Edit(kGeneral, "Model", "Model = PINHOLE"), "unknown model 'PINHOLE'");
  ExpectRejected(Edit(kGeneral, "Model", "Model = CAHVOR = perspective, distortion"),
                 "key 'E' is not part of a CAHVOR model");
  ExpectRejected(Edit(kGeneral, "Dimensions", "Dimensions = 640"), "key 'Dimensions'");
  ExpectRejected(Edit(kGeneral, "Dimensions", "Dimensions = -640 480"), "key 'Dimensions'");
  ExpectRejected(Edit(kGeneral, "", "T = 7"), "key 'T': expected 1, 2 or 3");
  ExpectRejected(Edit(kGeneral, "", "P = 0.5"), "key 'P' without key 'T'");
  ExpectRejected(Edit(Edit(kGeneral, "Model", ""), "", "T = 3"), "needs key 'P'");
  ExpectRejected(Edit(kGeneral, "Model", ""), "key 'E' without a model type");
  ExpectRejected(Edit(kGeneral, "H", "H = 0 0 0"), "degenerate");
}

TEST(CameraModelRead, NamesTheFileItCannotRead) {
  const auto m = ReadCameraModel("/nonexistent/left.cahvore");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("/nonexistent/left.cahvore"), std::string::npos);
}

TEST(CameraModelWrite, RoundTripsEveryKindExactly) {
  for (const CameraModel& model : {testing::TestbedLeft(), testing::VwFisheye(),
                                   testing::TestbedCahvor(), testing::TestbedCahv()}) {
    const std::string text = FormatCameraModel(model);
    const auto again = ParseCameraModel(text, "written");
    ASSERT_TRUE(again.ok()) << again.status().message() << "\n" << text;
    double a[kMaxCameraParams], b[kMaxCameraParams];
    model.ToParams(a);
    again->ToParams(b);
    for (int i = 0; i < model.NumParams(); ++i) EXPECT_EQ(a[i], b[i]) << "param " << i;
    EXPECT_EQ(FormatCameraModel(*again), text);
  }
}

TEST(CameraModelWrite, WritesCahvoreTypesOneAndTwoAsTheEquivalentGeneralModel) {
  const CameraModel fisheye = testing::VwFisheye(CahvoreType::kFisheye);
  const std::string text = FormatCameraModel(fisheye);
  EXPECT_NE(text.find("Model = CAHVORE3,0 = general"), std::string::npos) << text;
  const auto again = ParseCameraModel(text, "written");
  ASSERT_TRUE(again.ok());
  const Eigen::Vector3d p = fisheye.c + fisheye.a + Eigen::Vector3d(0.3, 0.2, -0.1);
  EXPECT_EQ(ProjectToPixel(fisheye, p).value(), ProjectToPixel(*again, p).value());
}

}  // namespace
}  // namespace vgm
