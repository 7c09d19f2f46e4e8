// vgm: ground-side analysis from the command line (docs/interfaces.md §5).
// Data on stdin/stdout as CSV, diagnostics on stderr; exit 0 ok, 1 internal error,
// 2 bad usage or bad input, 3 no solution.
#include <CLI/CLI.hpp>
#include <iostream>
#include <tuple>

#include "imaging_verbs.h"
#include "science_verbs.h"
#include "verbs.h"
#include "vgm/common/command_line.h"

namespace {

int Finish(const vgm::Status& status) {
  if (!status.ok()) std::cerr << "vgm: " << status.message() << "\n";
  return vgm::ExitCode(status);
}

}  // namespace

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  CLI::App app{"vgm: vision-guided manipulation, ground-side analysis"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vgm 0.1.0");
  vgm::Status status;
  auto run = [&status](auto fn) { return [&status, fn]() { status = fn(); }; };

  // camera
  auto* camera = app.add_subcommand("camera", "camera models: project, unproject, convert");
  camera->require_subcommand(1);
  vgm::cli::ProjectOptions project;
  auto* project_cmd =
      camera->add_subcommand("project", "rover-frame points (x,y,z on stdin) to pixels (u,v)");
  project_cmd->add_option("MODEL", project.model_path, ".cahv/.cahvor/.cahvore file")->required();
  project_cmd->add_flag("--allow-outside", project.allow_outside,
                        "write pixels that fall outside the image instead of failing");
  project_cmd->callback(run([&] { return vgm::cli::CameraProject(project, std::cin, std::cout); }));

  vgm::cli::UnprojectOptions unproject;
  auto* unproject_cmd = camera->add_subcommand(
      "unproject", "pixels (u,v on stdin) to rays (x,y,z origin, dx,dy,dz unit direction)");
  unproject_cmd->add_option("MODEL", unproject.model_path, ".cahv/.cahvor/.cahvore file")
      ->required();
  unproject_cmd->add_flag("--allow-outside", unproject.allow_outside,
                          "accept pixels outside the image");
  unproject_cmd->callback(
      run([&] { return vgm::cli::CameraUnproject(unproject, std::cin, std::cout); }));

  std::string convert_in, convert_out;
  auto* convert_cmd = camera->add_subcommand(
      "convert", "rewrite a model in the canonical form (e.g. from the older T/P spelling)");
  convert_cmd->add_option("IN", convert_in, "model file to read")->required();
  convert_cmd->add_option("OUT", convert_out, "model file to write")->required();
  convert_cmd->callback(run([&] { return vgm::cli::CameraConvert(convert_in, convert_out); }));

  // stereo
  auto* stereo = app.add_subcommand("stereo", "stereo pairs: triangulate");
  stereo->require_subcommand(1);
  vgm::cli::TriangulateOptions triangulate;
  auto* triangulate_cmd = stereo->add_subcommand(
      "triangulate", "pixel pairs (ul,vl,ur,vr on stdin) to rover-frame points (x,y,z)");
  triangulate_cmd->add_option("LEFT", triangulate.left_path, "left camera model")->required();
  triangulate_cmd->add_option("RIGHT", triangulate.right_path, "right camera model")->required();
  triangulate_cmd->add_option("--sigma-px", triangulate.sigma_px,
                              "pixel noise (1 sigma, px): adds covariance columns "
                              "cxx,cxy,cxz,cyy,cyz,czz (m^2)");
  triangulate_cmd->add_flag("--allow-outside", triangulate.allow_outside,
                            "accept pixels outside the image");
  triangulate_cmd->callback(
      run([&] { return vgm::cli::StereoTriangulate(triangulate, std::cin, std::cout); }));

  // arm
  auto* arm = app.add_subcommand("arm", "arm kinematics: fk, ik");
  arm->require_subcommand(1);
  std::string fk_arm;
  auto* fk_cmd = arm->add_subcommand("fk", "joint angles (q1,...,qN on stdin) to tool points");
  fk_cmd->add_option("ARM", fk_arm, "arm.json")->required();
  fk_cmd->callback(run([&] { return vgm::cli::ArmFk(fk_arm, std::cin, std::cout); }));

  vgm::cli::IkOptions ik;
  auto* ik_cmd = arm->add_subcommand(
      "ik",
      "tool points (x,y,z on stdin) to joint angles within the limits, closest to a "
      "reference pose");
  ik_cmd->add_option("ARM", ik.arm_path, "arm.json")->required();
  ik_cmd->add_option("--reference", ik.reference,
                     "reference pose q1,...,qN (rad); default: the middle of each joint range");
  ik_cmd->callback(run([&] { return vgm::cli::ArmIk(ik, std::cin, std::cout); }));

  // science
  vgm::cli::SimulateOptions simulate;
  auto* simulate_cmd = app.add_subcommand(
      "simulate", "a data set (nominal models, samples, truth) from the simulated testbed");
  simulate_cmd
      ->add_option("TESTBED", simulate.testbed_dir,
                   "folder with left/right.cahvore, arm.json, grid.json")
      ->required();
  simulate_cmd->add_option("--out", simulate.out_dir, "data set folder to write")->required();
  simulate_cmd->add_option("--seed", simulate.seed, "seed of the truth and the noise")
      ->capture_default_str();
  simulate_cmd
      ->add_option("--errors", simulate.errors,
                   "error sources: all, none, or a list of camera, mount, joint_offsets, "
                   "link_lengths, twists, base, droop, backlash, quantization, "
                   "trajectory, detection")
      ->capture_default_str();
  simulate_cmd
      ->add_option("--forms", simulate.forms,
                   "how the effects are simulated: default, or a list of droop=joint|payload|"
                   "bending, backlash=deadband|hysteresis, thermal, bar_flex, detection_bias, "
                   "scale=X (perturbation sizes times X)")
      ->capture_default_str();
  simulate_cmd->add_flag("--images", simulate.images,
                         "observe through rendered images (DATASET/images) and the fiducial "
                         "detector instead of noisy projections");
  simulate_cmd->add_option(
      "--sun", simulate.sun_deg,
      "AZIMUTH,ELEVATION (deg, azimuth from +x toward +y): with --images, the sun "
      "for every image, the arm's links casting its shadows on the plate");
  simulate_cmd->callback(run([&] { return vgm::cli::Simulate(simulate, std::cout); }));

  // imaging
  vgm::cli::DetectVerbOptions detect;
  auto* detect_cmd = app.add_subcommand(
      "detect", "the fiducial's centre in a grey PNG: u,v (sub-pixel) and a confidence");
  detect_cmd->add_option("IMAGE", detect.image_path, "8-bit or 16-bit grey PNG")->required();
  detect_cmd->add_option("--near", detect.near,
                         "predicted centre u,v (e.g. from the kinematics); default: search the "
                         "whole image");
  detect_cmd->add_option("--radius", detect.radius_px, "search radius around --near (px)")
      ->capture_default_str();
  detect_cmd->callback(run([&] { return vgm::cli::Detect(detect, std::cout, std::cerr); }));

  vgm::cli::RenderVerbOptions render;
  auto* render_cmd = app.add_subcommand(
      "render",
      "what a testbed camera sees of the fiducial plate, as a PNG; prints the centre's "
      "exact image u,v");
  render_cmd->add_option("TESTBED", render.testbed_dir, "folder with left/right.cahvore, arm.json")
      ->required();
  render_cmd->add_option("--camera", render.camera, "left or right")->capture_default_str();
  render_cmd->add_option("--joints", render.joints, "arm pose q1,...,qN (rad)");
  render_cmd->add_option("--target", render.target,
                         "plate centre x,y,z (rover frame, m), turned toward the cameras");
  render_cmd->add_option("--out", render.out_path, "PNG to write")->required();
  render_cmd->add_option("--seed", render.seed, "seed of the terrain and the noise")
      ->capture_default_str();
  render_cmd->add_option("--bit-depth", render.bit_depth, "8, 12 (16-bit PNG, sBIT 12) or 16")
      ->check(CLI::IsMember({8, 12, 16}))
      ->capture_default_str();
  render_cmd->add_flag("--random-conditions", render.random_conditions,
                       "draw exposure, light gradient, blur and noise from the seed");
  render_cmd->add_flag("--shadow", render.shadow, "a hard shadow edge through the plate centre");
  render_cmd->add_option("--occlusion", render.occlusion, "fraction of the plate hidden, [0, 1)");
  render_cmd->callback(run([&] { return vgm::cli::Render(render, std::cout); }));

  vgm::cli::DetectSweepOptions sweep;
  auto* sweep_cmd = app.add_subcommand(
      "detect-sweep",
      "the detector's accuracy on rendered images across a testbed's workspace, and its false "
      "detections on images without the fiducial");
  sweep_cmd->add_option("TESTBED", sweep.testbed_dir, "folder with the models and grid.json")
      ->required();
  sweep_cmd->add_option("--poses", sweep.poses, "images with the fiducial")->capture_default_str();
  sweep_cmd->add_option("--blank", sweep.blank, "images without it")->capture_default_str();
  sweep_cmd->add_option("--seed", sweep.seed, "seed of poses and conditions")
      ->capture_default_str();
  for (auto [flag, field, what] :
       {std::tuple{"--shadow", &sweep.shadow_probability, "a shadow edge across the plate"},
        {"--arm-shadow", &sweep.arm_shadow_probability,
         "the sun placed so that an arm link's shadow (with the sun's penumbra) crosses the plate"},
        {"--occlusion", &sweep.occlusion_probability, "a foreground occluder"},
        {"--saturation", &sweep.saturation_probability,
         "an over-exposure (1.2-2x) that clips the white squares"}}) {
    sweep_cmd->add_option(flag, *field, std::string("probability of ") + what)
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
  }
  sweep_cmd
      ->add_option("--sun-elevation", sweep.sun_elevation_deg,
                   "MIN,MAX: the sun's elevation for --arm-shadow (deg)")
      ->capture_default_str();
  sweep_cmd
      ->add_option("--bit-depth", sweep.bit_depth,
                   "8, 12 (16-bit PNG, sBIT 12) or 16; 0 alternates 8 and 16")
      ->check(CLI::IsMember({0, 8, 12, 16}))
      ->capture_default_str();
  sweep_cmd->add_option("--json", sweep.json_path, "also write the results as JSON");
  sweep_cmd->add_option(
      "--refused", sweep.refused_dir,
      "write each refused plate's view (4x crops) and refused.csv to this folder");
  sweep_cmd->callback(run([&] { return vgm::cli::DetectSweep(sweep, std::cout); }));

  vgm::cli::FitVerbOptions fit;
  auto* fit_cmd = app.add_subcommand("fit", "fit one correction model to training samples");
  fit_cmd->add_option("DATASET", fit.dataset_dir, "data set folder")->required();
  fit_cmd->add_option("--algorithm", fit.algorithm, "flight, hips, epec or dhtune")->required();
  fit_cmd->add_option("--train", fit.train_path, "sample CSV (default DATASET/train.csv)");
  fit_cmd->add_option("--out", fit.out_dir, "model folder to write")->required();
  fit_cmd->callback(run([&] { return vgm::cli::Fit(fit, std::cout); }));

  vgm::cli::ProposeOptions propose;
  auto* propose_cmd = app.add_subcommand(
      "propose", "joint commands (q1..qN) for stereo pixel targets (ul,vl,ur,vr on stdin)");
  propose_cmd->add_option("DATASET", propose.dataset_dir, "data set folder (nominal models)")
      ->required();
  propose_cmd->add_option("--model", propose.model_dir, "model folder written by vgm fit")
      ->required();
  propose_cmd->add_option("--online", propose.online_path,
                          "sample CSV of the poses already executed for these targets, newest "
                          "last (the online form)");
  propose_cmd->add_flag(
      "--with-prediction", propose.with_prediction,
      "add the column predicted_residual_mm (1 sigma, from the fit's covariance)");
  propose_cmd->callback(run([&] { return vgm::cli::Propose(propose, std::cin, std::cout); }));

  vgm::cli::EvaluateVerbOptions evaluate;
  auto* evaluate_cmd = app.add_subcommand(
      "evaluate", "the paper's static comparison (Table 1, Fig. 6) on a data set");
  evaluate_cmd->add_option("DATASET", evaluate.dataset_dir, "data set folder")->required();
  evaluate_cmd->add_option("--sizes", evaluate.sizes, "training sizes (default 1,5,10,25,50)");
  evaluate_cmd->add_option("--algorithms", evaluate.algorithms,
                           "algorithms (default flight,hips,epec,dhtune)");
  evaluate_cmd->add_option("--seed", evaluate.seed, "seed of the nested subsets")
      ->capture_default_str();
  evaluate_cmd->add_option("--json", evaluate.json_path, "also write the results as JSON");
  auto* online_flag =
      evaluate_cmd->add_flag("--online", evaluate.online,
                             "the online study (Figs. 7 and 8): residual per online step, executed "
                             "on the data set's simulated truth");
  evaluate_cmd
      ->add_option("--targets", evaluate.targets,
                   "the online study's test targets, spread through the test set")
      ->capture_default_str()
      ->needs(online_flag);
  evaluate_cmd->callback(run([&] { return vgm::cli::Evaluate(evaluate, std::cout); }));

  // demo
  std::string testbed = "data/testbed";
  auto* demo = app.add_subcommand("demo", "the geometry core end to end on a testbed folder");
  demo->add_option("TESTBED", testbed, "folder with left/right.cahvore, arm.json, grid.json")
      ->capture_default_str();
  demo->callback(run([&] { return vgm::cli::Demo(testbed, std::cout); }));

  if (auto exit = vgm::ParseCommandLine<CLI::ParseError>(app, argc, argv)) return *exit;
  std::cout.flush();
  if (!std::cout) return Finish(vgm::Internal("cannot write to stdout"));
  return Finish(status);
}
