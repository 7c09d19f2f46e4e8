// Google Benchmark for the geometry core: projection, unprojection, triangulation, FK and IK.
// Run: build/tests/bench/core_bench  (see docs/benchmarks.md)
#include <benchmark/benchmark.h>

#include <random>

#include "test_models.h"
#include "vgm/arm/dh_chain.h"
#include "vgm/camera/projection.h"
#include "vgm/stereo/triangulate.h"

namespace vgm {
namespace {

// Points in the camera's view at 0.3 to 5 m, seeded.
Eigen::Matrix3Xd PointsInView(const CameraModel& model, int count) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0, model.width - 1), v(0, model.height - 1),
      range(0.3, 5.0);
  Eigen::Matrix3Xd points(3, count);
  for (int i = 0; i < count; ++i) {
    const Ray ray = PixelToRay(model, {u(rng), v(rng)}).value();
    points.col(i) = ray.origin_Rover + range(rng) * ray.direction_Rover;
  }
  return points;
}

CameraModel ModelFor(int index) {
  switch (index) {
    case 0:
      return testing::TestbedCahv();
    case 1:
      return testing::TestbedCahvor();
    case 2:
      return testing::TestbedLeft();  // CAHVORE general, E = 0
    default:
      return testing::VwFisheye();  // CAHVORE general, E != 0
  }
}
const char* kModelNames[] = {"CAHV", "CAHVOR", "CAHVORE_E0", "CAHVORE_E"};

void BM_ProjectToPixels(benchmark::State& state) {
  const CameraModel model = ModelFor(static_cast<int>(state.range(0)));
  const Eigen::Matrix3Xd points = PointsInView(model, 1 << 16);
  Eigen::Matrix2Xd uv;
  std::vector<CameraResult> results;
  for (auto _ : state) {
    const int failures = ProjectToPixels(model, points, &uv, &results);
    benchmark::DoNotOptimize(uv.data());
    if (failures) state.SkipWithError("projection failed");
  }
  state.SetItemsProcessed(state.iterations() * points.cols());
  state.SetLabel(kModelNames[state.range(0)]);
}
BENCHMARK(BM_ProjectToPixels)->DenseRange(0, 3);

void BM_PixelToRay(benchmark::State& state) {
  const CameraModel model = ModelFor(static_cast<int>(state.range(0)));
  double params[kMaxCameraParams];
  model.ToParams(params);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, model.width - 1), v(0, model.height - 1);
  std::vector<Eigen::Vector2d> pixels(4096);
  for (auto& p : pixels) p = {u(rng), v(rng)};
  double origin[3], direction[3];
  for (auto _ : state) {
    for (const auto& p : pixels) {
      PixelToRay(model.kind, params, p.data(), origin, direction);
      benchmark::DoNotOptimize(direction);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pixels.size()));
  state.SetLabel(kModelNames[state.range(0)]);
}
BENCHMARK(BM_PixelToRay)->DenseRange(0, 3);

void BM_ProjectWithJacobians(benchmark::State& state) {
  const CameraModel model = ModelFor(static_cast<int>(state.range(0)));
  const Eigen::Matrix3Xd points = PointsInView(model, 256);
  for (auto _ : state) {
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
      auto jac = ProjectWithJacobians(model, points.col(i));
      benchmark::DoNotOptimize(jac);
    }
  }
  state.SetItemsProcessed(state.iterations() * points.cols());
  state.SetLabel(kModelNames[state.range(0)]);
}
BENCHMARK(BM_ProjectWithJacobians)->DenseRange(0, 3);

void BM_Triangulate(benchmark::State& state) {
  const CameraModel left = testing::TestbedLeft();
  const CameraModel right = testing::TestbedRight();
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(0.75, 0.99), y(-0.22, 0.02), z(-0.05, 0.13);
  for (int i = 0; i < 256; ++i) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    pairs.emplace_back(ProjectToPixel(left, p).value(), ProjectToPixel(right, p).value());
  }
  for (auto _ : state) {
    for (const auto& [l, r] : pairs) {
      auto point = Triangulate(left, right, l, r, 0.1);
      benchmark::DoNotOptimize(point);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(pairs.size()));
}
BENCHMARK(BM_Triangulate);

DhChain TestbedChain() {
  return DhChain(ReadArmModel(testing::SourcePath("data/testbed/arm.json")).value());
}

void BM_ForwardKinematics(benchmark::State& state) {
  const DhChain chain = TestbedChain();
  Eigen::VectorXd q(5);
  q << 0.1, 1.0, -1.5, 0.2, 0.3;
  for (auto _ : state) {
    benchmark::DoNotOptimize(chain.ToolPosition(q));
    q[0] += 1e-9;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardKinematics);

void BM_ToolJacobian(benchmark::State& state) {
  const DhChain chain = TestbedChain();
  Eigen::VectorXd q(5);
  q << 0.1, 1.0, -1.5, 0.2, 0.3;
  for (auto _ : state) benchmark::DoNotOptimize(chain.ToolJacobian(q));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ToolJacobian);

// IK over the paper's 100-point grid from the mid-range reference, per target.
void BM_InverseKinematics(benchmark::State& state) {
  const DhChain chain = TestbedChain();
  std::vector<Eigen::Vector3d> grid;
  for (double x : {0.75, 0.81, 0.87, 0.93, 0.99}) {
    for (double y : {-0.22, -0.16, -0.10, -0.04, 0.02}) {
      for (double z : {-0.05, 0.01, 0.07, 0.13}) grid.emplace_back(x, y, z);
    }
  }
  const Eigen::VectorXd reference = chain.MidRange();
  for (auto _ : state) {
    for (const auto& target : grid) {
      auto solution = chain.SolvePosition(target, reference);
      if (!solution.ok()) state.SkipWithError("IK failed");
      benchmark::DoNotOptimize(solution);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(grid.size()));
}
BENCHMARK(BM_InverseKinematics)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vgm

BENCHMARK_MAIN();
