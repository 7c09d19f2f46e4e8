// Google Benchmark for the imaging: rendering the fiducial and detecting it.
// Run: build/tests/bench/imaging_bench  (see docs/benchmarks.md)
#include <benchmark/benchmark.h>

#include "imaging_fixtures.h"
#include "test_models.h"
#include "vgm/imaging/detect.h"
#include "vgm/imaging/fiducial.h"
#include "vgm/imaging/render.h"
#include "vgm/io/dataset.h"

namespace vgm {
namespace {

// 0: the testbed hazcam (640 x 480, CAHVORE); 1: the Vision Workbench fisheye (1024 x 1024,
// CAHVORE with a moving pupil). The plate 0.5 m in front, facing the camera, a little turned.
struct Scene {
  CameraModel camera;
  Eigen::Isometry3d X_RoverPlate;
};

Scene SceneFor(int index) {
  Scene s;
  s.camera = index == 0 ? testing::TestbedLeft() : testing::VwFisheye();
  const Eigen::Vector3d h = (s.camera.h - s.camera.h.dot(s.camera.a) * s.camera.a).normalized();
  const Eigen::Vector3d p = s.camera.c + 0.5 * (s.camera.a + 0.2 * h).normalized();
  s.X_RoverPlate = testing::PlateFacing(p, s.camera.c - p, 0.4, 0.3);
  return s;
}

RenderOptions Conditions() {
  RenderOptions o;
  o.gradient_per_m = {5, -3};
  return o;
}

void BM_Render(benchmark::State& state) {
  const Scene scene = SceneFor(int(state.range(0)));
  RenderOptions o = Conditions();
  for (auto _ : state) {
    ++o.seed;
    benchmark::DoNotOptimize(RenderFiducial(scene.camera, scene.X_RoverPlate, o));
  }
  state.SetLabel(std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height));
}
BENCHMARK(BM_Render)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// With a prediction 15 px off (the kinematic one), and over the whole image.
void BM_Detect(benchmark::State& state) {
  const Scene scene = SceneFor(int(state.range(0)));
  const Rendering r = RenderFiducial(scene.camera, scene.X_RoverPlate, Conditions()).value();
  DetectOptions options;
  if (state.range(1)) options.near = *r.uv_centre + Eigen::Vector2d(12, -9);
  for (auto _ : state) {
    auto found = DetectFiducial(r.image, options);
    if (!found.ok()) state.SkipWithError(found.status().message().c_str());
    benchmark::DoNotOptimize(found);
  }
  state.SetLabel(std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height) +
                 (state.range(1) ? " near" : " whole image"));
}
BENCHMARK(BM_Detect)->Args({0, 1})->Args({0, 0})->Args({1, 1})->Args({1, 0})->Unit(
    benchmark::kMillisecond);

// The testbed's left hazcam looking at the arm presenting the plate at a grid target: the links
// drawn (boxes 6 x 5 cm), the plate's near side in front of the wrist.
struct ArmScene {
  CameraModel camera;
  Eigen::Isometry3d X_RoverPlate;
  RenderOptions options;
};

ArmScene TestbedArmScene() {
  const NominalSystem system = ReadNominalSystem(testing::SourcePath("data/testbed")).value();
  const DhChain chain(system.arm);
  const Eigen::VectorXd q =
      SolvePresenting(chain, Eigen::Vector3d(0.87, -0.10, 0.07),
                      0.5 * (system.left.c + system.right.c), chain.MidRange())
          .value();
  ArmScene scene{system.left, PlatePose(chain, q), Conditions()};
  scene.options.links_Rover = ArmLinkBoxes(chain, q, 0.06, 0.05);
  return scene;
}

void BM_RenderWithTheArm(benchmark::State& state) {
  ArmScene scene = TestbedArmScene();
  for (auto _ : state) {
    ++scene.options.seed;
    benchmark::DoNotOptimize(RenderFiducial(scene.camera, scene.X_RoverPlate, scene.options));
  }
}
BENCHMARK(BM_RenderWithTheArm)->Unit(benchmark::kMillisecond);

void BM_DetectWithTheArm(benchmark::State& state) {
  const ArmScene scene = TestbedArmScene();
  const Rendering r = RenderFiducial(scene.camera, scene.X_RoverPlate, scene.options).value();
  DetectOptions options;
  if (state.range(0)) options.near = *r.uv_centre + Eigen::Vector2d(12, -9);
  for (auto _ : state) {
    auto found = DetectFiducial(r.image, options);
    if (!found.ok()) state.SkipWithError(found.status().message().c_str());
    benchmark::DoNotOptimize(found);
  }
  state.SetLabel(state.range(0) ? "near" : "whole image");
}
BENCHMARK(BM_DetectWithTheArm)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vgm

BENCHMARK_MAIN();
