// The `vgm` executable as a user runs it: CSV on stdin, exit codes, messages on stderr.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#ifndef VGM_BINARY
#error "VGM_BINARY must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class VgmCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vgm_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `vgm ARGS < stdin`, bounded to 180 s: a hang guard, wide enough for a starved CPU.
  CliRun Vgm(const std::string& args, const std::string& stdin_text = "") {
    const fs::path in = dir_ / "stdin.csv", out = dir_ / "stdout", err = dir_ / "stderr";
    std::ofstream(in) << stdin_text;
    const std::string command = "timeout 180 " + std::string(VGM_BINARY) + " " + args + " < " +
                                in.string() + " > " + out.string() + " 2> " + err.string();
    const int status = std::system(command.c_str());
    CliRun run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = Slurp(out);
    run.err = Slurp(err);
    return run;
  }

  static std::string Data(const std::string& relative) {
    return std::string(VGM_SOURCE_DIR) + "/" + relative;
  }
  fs::path dir_;
};

const std::string kLeft = "data/testbed/left.cahvore";
const std::string kRight = "data/testbed/right.cahvore";
const std::string kArm = "data/testbed/arm.json";

TEST_F(VgmCli, ProjectsAndTriangulatesBackThroughThePipeline) {
  const std::string points = "x,y,z\n0.8,-0.1,0.05\n0.95,-0.2,0.1\n";
  const CliRun left = Vgm("camera project " + Data(kLeft), points);
  const CliRun right = Vgm("camera project " + Data(kRight), points);
  ASSERT_EQ(left.exit_code, 0) << left.err;
  ASSERT_EQ(right.exit_code, 0) << right.err;
  EXPECT_EQ(left.out.substr(0, 4), "u,v\n");
  // Join the two pixel files into ul,vl,ur,vr.
  std::istringstream l(left.out), r(right.out);
  std::string ll, rl, stereo = "ul,vl,ur,vr\n";
  std::getline(l, ll);
  std::getline(r, rl);
  while (std::getline(l, ll) && std::getline(r, rl)) stereo += ll + "," + rl + "\n";
  const CliRun tri = Vgm("stereo triangulate " + Data(kLeft) + " " + Data(kRight), stereo);
  ASSERT_EQ(tri.exit_code, 0) << tri.err;
  std::istringstream t(tri.out);
  std::string header, row;
  std::getline(t, header);
  EXPECT_EQ(header, "x,y,z");
  double x, y, z;
  char comma;
  std::getline(t, row);
  std::istringstream(row) >> x >> comma >> y >> comma >> z;
  EXPECT_NEAR(x, 0.8, 1e-9);
  EXPECT_NEAR(y, -0.1, 1e-9);
  EXPECT_NEAR(z, 0.05, 1e-9);

  const CliRun cov =
      Vgm("stereo triangulate --sigma-px 0.1 " + Data(kLeft) + " " + Data(kRight), stereo);
  ASSERT_EQ(cov.exit_code, 0) << cov.err;
  EXPECT_EQ(cov.out.substr(0, cov.out.find('\n')), "x,y,z,cxx,cxy,cxz,cyy,cyz,czz");
}

TEST_F(VgmCli, UnprojectsToUnitRays) {
  const CliRun run = Vgm("camera unproject " + Data(kLeft), "u,v\n319.5,239.5\n0,0\n");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::istringstream s(run.out);
  std::string header, row;
  std::getline(s, header);
  EXPECT_EQ(header, "x,y,z,dx,dy,dz");
  std::getline(s, row);
  double v[6];
  char comma;
  std::istringstream r(row);
  r >> v[0];
  for (int i = 1; i < 6; ++i) r >> comma >> v[i];
  EXPECT_NEAR(v[0], 0.45, 1e-12);
  EXPECT_NEAR(std::hypot(v[3], v[4], v[5]), 1.0, 1e-15);
  EXPECT_NEAR(v[3], std::sqrt(0.5), 1e-9);  // the principal point looks along A
}

TEST_F(VgmCli, RefusesAPointBehindTheCameraNamingTheLineAndWritesNothing) {
  const CliRun run = Vgm("camera project " + Data(kLeft), "x,y,z\n0.8,-0.1,0.05\n0.0,-0.15,-0.9\n");
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_NE(run.err.find("stdin:3"), std::string::npos) << run.err;
  EXPECT_EQ(run.out, "");
}

TEST_F(VgmCli, RefusesAPixelOutsideTheImageUnlessAllowed) {
  const std::string far_point = "x,y,z\n0.9,1.5,0.05\n";
  const CliRun project = Vgm("camera project " + Data(kLeft), far_point);
  EXPECT_EQ(project.exit_code, 3);
  EXPECT_NE(project.err.find("outside the 640x480 image"), std::string::npos) << project.err;
  EXPECT_EQ(Vgm("camera project --allow-outside " + Data(kLeft), far_point).exit_code, 0);

  const CliRun unproject = Vgm("camera unproject " + Data(kLeft), "u,v\n10,10\n700,10\n");
  EXPECT_EQ(unproject.exit_code, 2);
  EXPECT_NE(unproject.err.find("stdin:3: pixel (700, 10) is outside the 640x480 image"),
            std::string::npos)
      << unproject.err;
}

TEST_F(VgmCli, RejectsMalformedCsvWithFileAndLine) {
  const CliRun header = Vgm("camera project " + Data(kLeft), "a,b,c\n1,2,3\n");
  EXPECT_EQ(header.exit_code, 2);
  EXPECT_NE(header.err.find("stdin:1: expected the header 'x,y,z'"), std::string::npos)
      << header.err;
  const CliRun value = Vgm("camera project " + Data(kLeft), "x,y,z\n1,2,3\n1,oops,3\n");
  EXPECT_EQ(value.exit_code, 2);
  EXPECT_NE(value.err.find("stdin:3: column 'y': 'oops' is not a number"), std::string::npos);
}

TEST_F(VgmCli, RejectsABadModelFileNamingIt) {
  const fs::path bad = dir_ / "bad.cahvore";
  std::ofstream(bad) << "Dimensions = 640 480\nModel = CAHV = perspective, linear\nC = 0 0 0\n"
                        "A = 2 0 0\nH = 0 1 0\nV = 0 0 1\n";
  const CliRun run = Vgm("camera project " + bad.string(), "x,y,z\n1,0,0\n");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find(bad.string() + ":4: key 'A': not a unit vector"), std::string::npos)
      << run.err;
  const CliRun missing = Vgm("camera project /nonexistent.cahvore", "x,y,z\n");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/nonexistent.cahvore"), std::string::npos);
}

TEST_F(VgmCli, ConvertsTheOlderSpellingToTheCanonicalForm) {
  const fs::path old = dir_ / "old.cahvore";
  const fs::path out = dir_ / "new.cahvore";
  std::ofstream(old) << "Dimensions = 640 480\nT = 2\nC = 0 0 0\nA = 1 0 0\nH = 300 500 0\n"
                        "V = 200 0 500\nO = 1 0 0\nR = 0 0 0\nE = 0.001 0 0\n";
  const CliRun run = Vgm("camera convert " + old.string() + " " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string text = Slurp(out);
  EXPECT_NE(text.find("Model = CAHVORE3,0 = general"), std::string::npos) << text;
  EXPECT_NE(text.find("E = 0.001 0 0"), std::string::npos) << text;
}

TEST_F(VgmCli, ProjectsWithASizelessModelOnlyWhenNoPixelCheckIsAsked) {
  const fs::path vw = dir_ / "vw.cahvore";
  std::ofstream(vw) << "T = 2\nC = 0 0 0\nA = 1 0 0\nH = 300 500 0\n"
                       "V = 200 0 500\nO = 1 0 0\nR = 0 0 0\nE = 0.001 0 0\n";
  const CliRun checked = Vgm("camera project " + vw.string(), "x,y,z\n1,0,0\n");
  EXPECT_EQ(checked.exit_code, 2);
  EXPECT_NE(checked.err.find(vw.string() + ": no 'Dimensions' line"), std::string::npos)
      << checked.err;
  const CliRun unchecked = Vgm("camera project --allow-outside " + vw.string(), "x,y,z\n1,0,0\n");
  ASSERT_EQ(unchecked.exit_code, 0) << unchecked.err;
  EXPECT_EQ(unchecked.out, "u,v\n300,200\n");
}

TEST_F(VgmCli, RunsForwardAndInverseKinematics) {
  const CliRun ik = Vgm("arm ik " + Data(kArm), "x,y,z\n0.87,-0.1,0.07\n0.75,-0.22,-0.05\n");
  ASSERT_EQ(ik.exit_code, 0) << ik.err;
  EXPECT_EQ(ik.out.substr(0, ik.out.find('\n')), "q1,q2,q3,q4,q5");
  const CliRun fk = Vgm("arm fk " + Data(kArm), ik.out);
  ASSERT_EQ(fk.exit_code, 0) << fk.err;
  std::istringstream s(fk.out);
  std::string header, row;
  std::getline(s, header);
  std::getline(s, row);
  double x, y, z;
  char comma;
  std::istringstream(row) >> x >> comma >> y >> comma >> z;
  EXPECT_NEAR(x, 0.87, 1e-7);
  EXPECT_NEAR(y, -0.1, 1e-7);
  EXPECT_NEAR(z, 0.07, 1e-7);
}

TEST_F(VgmCli, KinematicsRefuseBadJointsAndUnreachableTargets) {
  const CliRun limits = Vgm("arm fk " + Data(kArm), "q1,q2,q3,q4,q5\n0,0,0,0,0\n9,0,0,0,0\n");
  EXPECT_EQ(limits.exit_code, 2);
  EXPECT_NE(limits.err.find("stdin:3: joint 1 (shoulder_azimuth) = 9 rad is outside its limits"),
            std::string::npos)
      << limits.err;
  const CliRun columns = Vgm("arm fk " + Data(kArm), "q1,q2,q3\n0,0,0\n");
  EXPECT_EQ(columns.exit_code, 2);
  const CliRun reach = Vgm("arm ik " + Data(kArm), "x,y,z\n0.87,-0.1,0.07\n3,0,0\n");
  EXPECT_EQ(reach.exit_code, 3);
  EXPECT_NE(reach.err.find("stdin:3: target (3, 0, 0) is out of reach"), std::string::npos)
      << reach.err;
  EXPECT_EQ(reach.out, "");
  const CliRun reference = Vgm("arm ik --reference 0,0 " + Data(kArm), "x,y,z\n0.87,-0.1,0.07\n");
  EXPECT_EQ(reference.exit_code, 2);
  EXPECT_NE(reference.err.find("--reference: expected 5"), std::string::npos);
}

TEST_F(VgmCli, EveryVerbHasHelpAndBadUsageExitsTwo) {
  for (const char* verb : {"", "camera", "camera project", "camera unproject", "camera convert",
                           "stereo", "stereo triangulate", "arm", "arm fk", "arm ik", "demo"}) {
    SCOPED_TRACE(verb);
    const CliRun run = Vgm(std::string(verb) + " --help");
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find("Usage"), std::string::npos) << run.out;
  }
  EXPECT_EQ(Vgm("").exit_code, 2);
  EXPECT_EQ(Vgm("teleport").exit_code, 2);
  EXPECT_EQ(Vgm("camera project").exit_code, 2);
  EXPECT_EQ(Vgm("stereo triangulate a b --sigma-px x").exit_code, 2);
}

TEST_F(VgmCli, RunsTheGeometryDemo) {
  const CliRun run = Vgm("demo " + Data("data/testbed"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("seen by both cameras:   100 / 100"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("reached by the arm:     100 / 100"), std::string::npos) << run.out;
}

}  // namespace

namespace {

class VgmScienceCli : public VgmCli {
 protected:
  void SetUp() override {
    VgmCli::SetUp();
    dataset_ = (dir_ / "dataset").string();
    const CliRun run = Vgm("simulate " + Data("data/testbed") + " --out " + dataset_ + " --seed 4");
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  std::string dataset_;
};

TEST_F(VgmScienceCli, SimulateWritesADataSetAndItsTruth) {
  for (const char* file :
       {"left.cahvore", "right.cahvore", "arm.json", "train.csv", "test.csv", "truth/left.cahvore",
        "truth/right.cahvore", "truth/arm.json", "truth/truth.json", "truth/test_truth.csv",
        "truth/train_truth.csv", "truth/split.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(dataset_) / file)) << file;
  }
  const std::string train = Slurp(fs::path(dataset_) / "train.csv");
  EXPECT_EQ(train.substr(0, train.find('\n')), "q1,q2,q3,q4,q5,ul,vl,ur,vr");
  EXPECT_EQ(std::count(train.begin(), train.end(), '\n'), 51);
  // Each sample file's approach companion: a header and one row per sample.
  const std::string approach = Slurp(fs::path(dataset_) / "train_approach.csv");
  EXPECT_EQ(approach.substr(0, approach.find('\n')), "a1,a2,a3,a4,a5");
  EXPECT_EQ(std::count(approach.begin(), approach.end(), '\n'), 51);
  EXPECT_TRUE(fs::exists(fs::path(dataset_) / "test_approach.csv"));
  // The same seed gives the same data set.
  const std::string again = (dir_ / "again").string();
  ASSERT_EQ(Vgm("simulate " + Data("data/testbed") + " --out " + again + " --seed 4").exit_code, 0);
  EXPECT_EQ(Slurp(fs::path(again) / "test.csv"), Slurp(fs::path(dataset_) / "test.csv"));
  EXPECT_EQ(Vgm("simulate " + Data("data/testbed") + " --out x --errors warp").exit_code, 2);
}

TEST_F(VgmScienceCli, FitWritesTheStandardFilesForEachAlgorithm) {
  const std::map<std::string, std::vector<std::string>> files = {
      {"flight", {"fit.json"}},
      {"hips", {"left.cahvore", "right.cahvore", "fit.json"}},
      {"epec", {"epec.csv", "fit.json"}},
      {"dhtune", {"arm.json", "fit.json"}},
      {"epec-interp", {"epec.csv", "fit.json"}},
      {"joint", {"left.cahvore", "right.cahvore", "arm.json", "compliance.json", "fit.json"}}};
  for (const auto& [algorithm, expected] : files) {
    SCOPED_TRACE(algorithm);
    const std::string out = (dir_ / ("model_" + algorithm)).string();
    const CliRun run = Vgm("fit " + dataset_ + " --algorithm " + algorithm + " --out " + out);
    ASSERT_EQ(run.exit_code, 0) << run.err;
    for (const std::string& f : expected) EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
    const std::string report = Slurp(fs::path(out) / "fit.json");
    EXPECT_NE(report.find("\"algorithm\": \"" + algorithm + "\""), std::string::npos) << report;
    EXPECT_NE(report.find("\"sample_count\": 50"), std::string::npos);
  }
  // The model keeps its training samples' approach, so that propose refits the same backlash.
  EXPECT_EQ(Slurp(dir_ / "model_joint" / "train_approach.csv"),
            Slurp(fs::path(dataset_) / "train_approach.csv"));
  EXPECT_NE(Slurp(dir_ / "model_joint" / "compliance.json").find("\"backlash_rad\": ["),
            std::string::npos);
  const std::string epec = Slurp(dir_ / "model_epec" / "epec.csv");
  EXPECT_EQ(epec.substr(0, epec.find('\n')), "x,y,z,dx,dy,dz");
  EXPECT_EQ(Vgm("fit " + dataset_ + " --algorithm magic --out m").exit_code, 2);
}

TEST_F(VgmScienceCli, ProposesJointCommandsStaticAndOnline) {
  const std::string model = (dir_ / "hips").string();
  ASSERT_EQ(Vgm("fit " + dataset_ + " --algorithm hips --out " + model).exit_code, 0);
  const std::string targets = "ul,vl,ur,vr\n320.1,260.4,250.2,260.8\n400.5,300.2,330.1,300.5\n";
  const CliRun run = Vgm("propose " + dataset_ + " --model " + model, targets);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 3);
  EXPECT_EQ(run.out.substr(0, run.out.find('\n')), "q1,q2,q3,q4,q5");
  // Online: the poses already executed for the targets (here: two training rows).
  const std::string train = Slurp(fs::path(dataset_) / "train.csv");
  std::istringstream lines(train);
  std::string header, a, b;
  std::getline(lines, header);
  std::getline(lines, a);
  std::getline(lines, b);
  const fs::path online = dir_ / "online.csv";
  std::ofstream(online) << header << "\n" << a << "\n" << b << "\n";
  const CliRun on =
      Vgm("propose " + dataset_ + " --model " + model + " --online " + online.string(), targets);
  ASSERT_EQ(on.exit_code, 0) << on.err;
  EXPECT_NE(on.out, run.out);
  // A target outside the image is bad input; a model folder that was never fit is refused.
  EXPECT_EQ(Vgm("propose " + dataset_ + " --model " + model, "ul,vl,ur,vr\n1,2,3\n").exit_code, 2);
  EXPECT_EQ(
      Vgm("propose " + dataset_ + " --model " + (dir_ / "nothing").string(), targets).exit_code, 2);
}

TEST_F(VgmScienceCli, EvaluatePrintsBothMetricsAndWritesJson) {
  const fs::path json = dir_ / "eval.json";
  const CliRun run = Vgm("evaluate " + dataset_ + " --json " + json.string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("oracle"), std::string::npos) << run.out;
  const std::string text = Slurp(json);
  for (const char* key :
       {"\"algorithms\"", "\"flight\"", "\"hips\"", "\"epec\"", "\"dhtune\"", "\"50\"",
        "\"mean_mm\"", "\"std_mm\"", "\"camera_px\"", "\"true_mean_mm\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  const CliRun online = Vgm("evaluate " + dataset_ + " --online --sizes 10 --algorithms hips,epec");
  ASSERT_EQ(online.exit_code, 0) << online.err;
  EXPECT_NE(online.out.find("step 4"), std::string::npos) << online.out;
  EXPECT_NE(online.out.find("floor (oracle)"), std::string::npos) << online.out;
  const CliRun stray = Vgm("evaluate " + dataset_ + " --targets 3");
  EXPECT_EQ(stray.exit_code, 2) << "--targets without --online";
  const CliRun bad = Vgm("evaluate " + dataset_ + " --sizes 1,60");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("60 is outside 0..50"), std::string::npos) << bad.err;
}

TEST_F(VgmScienceCli, RejectsABadDataSetNamingFileAndLine) {
  const fs::path test = fs::path(dataset_) / "test.csv";
  std::string text = Slurp(test);
  text += "0,0,0,0,0,1,2,3\n";
  std::ofstream(test) << text;
  const CliRun run = Vgm("evaluate " + dataset_);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("test.csv:51: expected 9 columns, got 8"), std::string::npos) << run.err;
}

}  // namespace

namespace {

// "u,v[,confidence]\n<row>\n..." -> the numbers of data row k (0-based, after the header).
std::vector<double> Row(const std::string& csv, long k = 0) {
  std::vector<double> values;
  std::stringstream lines(csv);
  std::string header, row, cell;
  std::getline(lines, header);
  for (long i = 0; i <= k; ++i) std::getline(lines, row);
  std::stringstream cells(row);
  while (std::getline(cells, cell, ',')) values.push_back(std::stod(cell));
  return values;
}

TEST_F(VgmCli, RendersAndDetectsTheFiducialToAFewHundredthsOfAPixel) {
  const std::string png = (dir_ / "plate.png").string();
  const CliRun render = Vgm("render " + Data("data/testbed") + " --target 0.87,-0.1,0.04 --out " +
                            png + " --random-conditions --seed 3");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const std::vector<double> truth = Row(render.out);
  ASSERT_EQ(truth.size(), 2u);
  for (const std::string& near : {std::string(""), " --near " + std::to_string(truth[0] + 15) +
                                                       "," + std::to_string(truth[1] - 10)}) {
    const CliRun detect = Vgm("detect " + png + near);
    ASSERT_EQ(detect.exit_code, 0) << detect.err;
    EXPECT_EQ(detect.out.substr(0, detect.out.find('\n')), "u,v,confidence");
    const std::vector<double> found = Row(detect.out);
    ASSERT_EQ(found.size(), 3u);
    EXPECT_LT(std::hypot(found[0] - truth[0], found[1] - truth[1]), 0.05) << near;
    EXPECT_GT(found[2], 0.5);
    EXPECT_NE(detect.err.find("contrast"), std::string::npos);
  }
  // 16-bit images too.
  ASSERT_EQ(
      Vgm("render " + Data("data/testbed") + " --target 0.87,-0.1,0.04 --bit-depth 16 --out " + png)
          .exit_code,
      0);
  EXPECT_EQ(Vgm("detect " + png).exit_code, 0);
}

TEST_F(VgmCli, DetectSaysWhyTheFiducialIsNotFoundAndRefusesBadInput) {
  const std::string png = (dir_ / "hidden.png").string();
  ASSERT_EQ(Vgm("render " + Data("data/testbed") +
                " --target 0.87,-0.1,0.04 --occlusion 0.7 --out " + png)
                .exit_code,
            0);
  const CliRun hidden = Vgm("detect " + png);
  EXPECT_EQ(hidden.exit_code, 3);
  EXPECT_NE(hidden.err.find("fiducial not found"), std::string::npos) << hidden.err;
  EXPECT_TRUE(hidden.out.empty());

  const CliRun bad_near = Vgm("detect " + png + " --near 12");
  EXPECT_EQ(bad_near.exit_code, 2);
  EXPECT_NE(bad_near.err.find("--near"), std::string::npos);
  const std::string csv = (dir_ / "not.png").string();
  std::ofstream(csv) << "u,v\n";
  const CliRun not_png = Vgm("detect " + csv);
  EXPECT_EQ(not_png.exit_code, 2);
  EXPECT_NE(not_png.err.find("not a PNG"), std::string::npos);
  EXPECT_EQ(Vgm("render " + Data("data/testbed") + " --joints 0,0 --out " + png).exit_code, 2);
}

TEST_F(VgmCli, DetectSweepReportsTheErrorDistributionAndFalseDetections) {
  const std::string json = (dir_ / "sweep.json").string();
  const CliRun run =
      Vgm("detect-sweep " + Data("data/testbed") + " --poses 12 --blank 6 --seed 2 --json " + json);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("false detections: 0"), std::string::npos) << run.out;
  const std::string text = Slurp(json);
  for (const char* key : {"\"error_px\"", "\"clear\"", "\"refusals\"", "\"false_detections\": 0",
                          "\"detect_ms\"", "\"within_0.1\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  // One condition at a time, 12-bit; a probability or a depth out of range is refused.
  const CliRun twelve = Vgm("detect-sweep " + Data("data/testbed") +
                            " --poses 4 --blank 2 --shadow 0 --saturation 1 --bit-depth 12");
  ASSERT_EQ(twelve.exit_code, 0) << twelve.err;
  EXPECT_NE(twelve.out.find("12 bit"), std::string::npos) << twelve.out;
  const CliRun bad_probability = Vgm("detect-sweep " + Data("data/testbed") + " --shadow 1.5");
  EXPECT_EQ(bad_probability.exit_code, 2);
  EXPECT_NE(bad_probability.err.find("--shadow"), std::string::npos) << bad_probability.err;
  EXPECT_EQ(Vgm("detect-sweep " + Data("data/testbed") + " --bit-depth 10").exit_code, 2);
}

TEST_F(VgmCli, DetectSweepCastsTheArmsLinksShadowsOnThePlateUnderALowSun) {
  const std::string json = (dir_ / "arm.json").string();
  const CliRun run = Vgm("detect-sweep " + Data("data/testbed") +
                         " --poses 6 --blank 0 --seed 4 --shadow 0 --occlusion 0 --arm-shadow 1 "
                         "--sun-elevation 5,20 --json " +
                         json);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("sun elevation 5-20 deg"), std::string::npos) << run.out;
  const std::string text = Slurp(json);
  auto count = [&](const std::string& key) {  // in "images"
    const size_t at = text.find("\"" + key + "\": ", text.find("\"images\": {"));
    return at == std::string::npos ? -1 : std::stoi(text.substr(at + key.size() + 4));
  };
  const int arm = count("arm_shadow"), missed = count("arm_shadow_missed");
  EXPECT_EQ(arm + missed, 6) << text;
  EXPECT_GE(arm, 4);  // a low sun finds a link to put across most plates
  EXPECT_EQ(count("shadow"), arm);
  const CliRun bad = Vgm("detect-sweep " + Data("data/testbed") + " --sun-elevation 50,10");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--sun-elevation 50,10"), std::string::npos) << bad.err;
}

TEST_F(VgmCli, DetectSweepKeepsTheViewOfEachPlateItRefusesOrMisreads) {
  const fs::path views = dir_ / "views";
  const CliRun run =
      Vgm("detect-sweep " + Data("data/testbed") +
          " --poses 16 --blank 0 --seed 1 --shadow 1 --occlusion 0 --refused " + views.string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const size_t at = run.out.find("refused: ");
  ASSERT_NE(at, std::string::npos) << run.out;
  const int refused = std::stoi(run.out.substr(at + 9));
  // One row per refused plate (and per plate found more than 0.1 px off), each with its image,
  // and the sheet of them all.
  std::istringstream csv(Slurp(views / "refused.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "pose,camera,u,v,reason");
  int refusals = 0, misreadings = 0;
  while (std::getline(csv, line)) {
    const std::string pose = line.substr(0, line.find(','));
    EXPECT_TRUE(fs::exists(views / ("pose_" + pose + ".png"))) << line;
    refusals += line.find(",\"fiducial not found: ") != std::string::npos;
    misreadings += line.find(" px off (standard error ") != std::string::npos;
  }
  EXPECT_EQ(refusals, refused);
  const int rows = refusals + misreadings;
  EXPECT_GT(rows, 0);  // every plate shadowed: today's detector refuses some (docs/results.md)
  EXPECT_TRUE(fs::exists(views / "sheet.png"));
  // A folder that cannot be made is named.
  const CliRun bad =
      Vgm("detect-sweep " + Data("data/testbed") + " --poses 1 --blank 0 --refused " +
          (views / "refused.csv" / "below").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--refused"), std::string::npos) << bad.err;
}

// A fixed sun for the data set: the arm's links cast their shadows on the plate where they
// happen to fall, and the detector sees them.
TEST_F(VgmCli, SimulateWithImagesUnderASunCastsTheArmsShadowsOnThePlate) {
  const std::string dataset = (dir_ / "sunlit").string();
  const CliRun run = Vgm("simulate " + Data("data/testbed") + " --out " + dataset +
                         " --seed 3 --images --sun 180,25");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("with a link's shadow across the plate"), std::string::npos) << run.out;
  // A target the shadow keeps the detector from is left out and named, not dropped silently.
  EXPECT_NE(run.out.find("targets left out, every take refused"), std::string::npos) << run.out;
  EXPECT_NE(Slurp(fs::path(dataset) / "truth/split.json").find("\"grid_index_refused\""),
            std::string::npos);
  const std::string imaging = Slurp(fs::path(dataset) / "truth/imaging.json");
  const size_t at = imaging.find("\"link_shadowed\": ");
  ASSERT_NE(at, std::string::npos) << imaging;
  EXPECT_GT(std::stoi(imaging.substr(at + 17)), 0) << imaging;
  EXPECT_NE(imaging.find("\"sun_deg\""), std::string::npos) << imaging;
  // A sun below the horizon, or one without images, is refused, naming the option.
  for (const char* bad : {" --images --sun 0,-5", " --sun 0,45"}) {
    const CliRun refused =
        Vgm("simulate " + Data("data/testbed") + " --out " + (dir_ / "refused").string() + bad);
    EXPECT_EQ(refused.exit_code, 2) << bad;
    EXPECT_NE(refused.err.find("--sun"), std::string::npos) << refused.err;
  }
}

// Every grid target is imaged and detected, or left out because the arm's own links hide its
// plate from a camera (the testbed's shoulder does, for the lowest, nearest targets): then
// imaging.json and split.json name it, with the detector's reason and the share hidden.
TEST_F(VgmCli, SimulateWithImagesRendersAndDetectsEverySample) {
  const std::string dataset = (dir_ / "imaged").string();
  const CliRun run =
      Vgm("simulate " + Data("data/testbed") + " --out " + dataset + " --seed 3 --images");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(fs::exists(fs::path(dataset) / "images/grid_001_left.png"));
  EXPECT_TRUE(fs::exists(fs::path(dataset) / "images/grid_100_right.png"));
  const nlohmann::json imaging =
      nlohmann::json::parse(Slurp(fs::path(dataset) / "truth/imaging.json"));
  const nlohmann::json split = nlohmann::json::parse(Slurp(fs::path(dataset) / "truth/split.json"));
  const size_t left_out = imaging.at("refused").size();
  EXPECT_LT(left_out, 20u) << imaging.dump(2);
  EXPECT_EQ(split.at("grid_index_refused").size(), left_out);
  size_t hidden = 0;  // left out with no detection: the links hide the plate
  for (const auto& refused : imaging.at("refused")) {
    const std::string reason = refused.at("reason").get<std::string>();
    hidden += reason.find("the arm's links hide ") != std::string::npos;
    EXPECT_TRUE(reason.find("the arm's links hide ") != std::string::npos ||
                reason.find("the two views disagree") != std::string::npos)
        << refused.dump();
  }
  // Two detected images for every target imaged (the one excluded from both halves included).
  EXPECT_EQ(imaging.at("images").get<size_t>(), 2 * (100 - hidden)) << imaging.dump(2);
  // The worst detection's image is named by its own grid target: that target's detected pixel
  // lies the worst error from the true plate centre's image.
  const std::string worst = imaging.at("detection_error_px").at("max_image").get<std::string>();
  const size_t grid_index = std::stoul(worst.substr(5, 3)) - 1;
  const bool right = worst.find("_right") != std::string::npos;
  bool checked = false;
  for (const std::string half : {"train", "test"}) {
    const auto& indexes = split.at("grid_index_" + half);
    const auto at = std::find(indexes.begin(), indexes.end(), grid_index);
    if (at == indexes.end()) continue;
    const long k = at - indexes.begin();
    const std::vector<double> detected = Row(Slurp(fs::path(dataset) / (half + ".csv")), k);
    const std::vector<double> p =
        Row(Slurp(fs::path(dataset) / "truth" / (half + "_truth.csv")), k);
    char point[96];
    std::snprintf(point, sizeof(point), "x,y,z\n%.17g,%.17g,%.17g\n", p[0], p[1], p[2]);
    const CliRun projected =
        Vgm("camera project " +
                (fs::path(dataset) / "truth" / (right ? "right.cahvore" : "left.cahvore")).string(),
            point);
    ASSERT_EQ(projected.exit_code, 0) << projected.err;
    const std::vector<double> truth_uv = Row(projected.out);
    const size_t u = detected.size() - (right ? 2 : 4);
    EXPECT_NEAR(std::hypot(detected[u] - truth_uv[0], detected[u + 1] - truth_uv[1]),
                imaging.at("detection_error_px").at("max").get<double>(), 1e-6)
        << worst;
    checked = true;
  }
  EXPECT_TRUE(checked) << worst << " is in neither half";
  // The detected pixels differ from the noisy projections of the plain simulation...
  const std::string plain = (dir_ / "plain").string();
  ASSERT_EQ(Vgm("simulate " + Data("data/testbed") + " --out " + plain + " --seed 3").exit_code, 0);
  EXPECT_NE(Slurp(fs::path(dataset) / "test.csv"), Slurp(fs::path(plain) / "test.csv"));
  // ...and the whole pipeline runs on them.
  const CliRun evaluate = Vgm("evaluate " + dataset + " --sizes 40");
  ASSERT_EQ(evaluate.exit_code, 0) << evaluate.err;
  EXPECT_NE(evaluate.out.find("hips"), std::string::npos);
}

TEST_F(VgmCli, EveryTestbedIsReachableAndSeenAndEveryFormSimulates) {
  // Each testbed's grid: reachable by the nominal arm, seen by both cameras with 20 px to spare
  // (simulate refuses a target that is not), with every error source and form on.
  for (const char* testbed : {"testbed", "long5", "offset6", "redundant7", "wide"}) {
    SCOPED_TRACE(testbed);
    const std::string out = (dir_ / testbed).string();
    const CliRun run =
        Vgm("simulate " + Data(std::string("data/") + testbed) + " --out " + out +
            " --seed 2 --forms droop=payload,backlash=hysteresis,thermal,bar_flex,detection_bias");
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_NE(run.out.find("50 training and 49 test samples"), std::string::npos) << run.out;
    EXPECT_NE(Slurp(fs::path(out) / "truth" / "truth.json").find("droop=payload"),
              std::string::npos);
  }
  const CliRun bad = Vgm("simulate " + Data("data/testbed") + " --out x --forms droop=rubber");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--forms: error form droop=rubber is not one of joint|payload|bending"),
            std::string::npos)
      << bad.err;
}

}  // namespace
