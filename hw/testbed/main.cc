// vgm-testbed: the simulated physical world in its own process. A Modbus TCP server for the
// joints (docs/interfaces.md §7) in front of a simulated truth, and the stereo cameras rendered
// from the true arm state by the fiducial renderer, served with the truth itself over gRPC.
//
// Prints one line when ready: "vgm-testbed ready modbus=HOST:PORT grpc=HOST:PORT joints=N".
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <iostream>

#include "vgm/arm/dh_chain.h"
#include "vgm/common/clock.h"
#include "vgm/common/command_line.h"
#include "vgm/common/stop_signals.h"
#include "vgm/imaging/fiducial.h"
#include "vgm/imaging/image.h"
#include "vgm/imaging/render.h"
#include "vgm/io/dataset.h"
#include "vgm/rpc/tls.h"
#include "vgm/sim/imaging.h"
#include "vgm/sim/simulated_truth.h"
#include "vgm/testbed/joint_simulator.h"
#include "vgm/testbed/modbus_controller_server.h"
#include "vgm/v1/testbed.grpc.pb.h"

namespace {

class TestbedServiceImpl final : public vgm::v1::TestbedService::Service {
 public:
  TestbedServiceImpl(std::shared_ptr<vgm::JointSimulator> sim, vgm::ModbusControllerServer* modbus,
                     uint64_t seed)
      : sim_(std::move(sim)), modbus_(modbus), chain_(sim_->truth().truth().arm), seed_(seed) {}

  grpc::Status Capture(grpc::ServerContext*, const vgm::v1::CaptureRequest*,
                       vgm::v1::StereoFrame* reply) override {
    const vgm::Execution now = sim_->Truth();
    const Eigen::Isometry3d X_RoverPlate = vgm::PlatePose(chain_, now.q_link);
    const uint64_t take = captures_++;
    // The true arm's links, as wide as the simulated data sets draw them, where the cameras see
    // them.
    const double width = vgm::ImagingOptions{}.link_width;
    const std::vector<vgm::SolidBox> links = vgm::ArmLinkBoxes(chain_, now.q_link, width, width);
    const vgm::CameraModel* cameras[2] = {&sim_->truth().truth().left,
                                          &sim_->truth().truth().right};
    std::string* out[2] = {reply->mutable_left_png(), reply->mutable_right_png()};
    for (int k = 0; k < 2; ++k) {
      vgm::RenderOptions options;
      options.seed = seed_ * 1000003u + take * 2u + static_cast<uint64_t>(k);
      options.links_Rover = links;
      auto rendering = vgm::RenderFiducial(*cameras[k], X_RoverPlate, options);
      if (!rendering.ok()) {
        return grpc::Status(grpc::StatusCode::INTERNAL, rendering.status().message());
      }
      *out[k] = vgm::EncodePng(rendering->image);
    }
    reply->set_unix_ms(vgm::UnixMs());
    return grpc::Status::OK;
  }

  grpc::Status GetTruth(grpc::ServerContext*, const vgm::v1::TruthRequest*,
                        vgm::v1::TestbedTruth* reply) override {
    const vgm::Execution now = sim_->Truth();
    const vgm::ControllerStatus status = sim_->Status();
    for (int i = 0; i < now.q_motor.size(); ++i) {
      reply->add_q_motor_rad(now.q_motor[i]);
      reply->add_q_link_rad(now.q_link[i]);
      reply->add_approach(static_cast<int32_t>(now.approach[i]));
    }
    reply->set_tool_x(now.p_Rover.x());
    reply->set_tool_y(now.p_Rover.y());
    reply->set_tool_z(now.p_Rover.z());
    reply->set_modbus_writes(modbus_->counters().writes);
    reply->set_moves_started(sim_->moves_started());
    reply->set_state(static_cast<uint32_t>(status.state));
    reply->set_fault(static_cast<uint32_t>(status.fault));
    reply->set_captures(captures_);
    reply->set_last_move_start_unix_us(sim_->last_move_start_unix_us());
    return grpc::Status::OK;
  }

  grpc::Status DropLink(grpc::ServerContext*, const vgm::v1::DropLinkRequest* request,
                        vgm::v1::DropLinkReply*) override {
    modbus_->DropLink(static_cast<int>(request->duration_ms()));
    return grpc::Status::OK;
  }

 private:
  std::shared_ptr<vgm::JointSimulator> sim_;
  vgm::ModbusControllerServer* modbus_;
  const vgm::DhChain chain_;
  const uint64_t seed_;
  std::atomic<uint64_t> captures_{0};
};

int Fail(const vgm::Status& status) {
  std::cerr << "vgm-testbed: " << status.message() << "\n";
  return vgm::ExitCode(status);
}

}  // namespace

int main(int argc, char** argv) {
  vgm::StopSignals stop_signals;  // before any thread exists
  CLI::App app{
      "vgm-testbed: simulated joints (Modbus TCP, docs/interfaces.md §7) and stereo cameras"};
  std::string nominal_dir, truth_dir, host = "127.0.0.1", errors = "all";
  int modbus_port = 0, grpc_port = 0, watchdog_ms = 1000;
  uint64_t seed = 1;
  double joint_speed = 0.5;
  app.add_option("nominal", nominal_dir, "nominal models: left/right.cahvore, arm.json")
      ->required();
  app.add_option("--truth", truth_dir,
                 "a data set written by `vgm simulate`: use its truth instead of drawing one");
  app.add_option("--seed", seed, "the drawn truth, trajectory errors and image noise");
  app.add_option("--errors", errors, "error sources of the drawn truth (see vgm simulate)");
  app.add_option("--host", host, "address to listen on");
  app.add_option("--modbus-port", modbus_port, "Modbus TCP port (0: ephemeral)");
  app.add_option("--grpc-port", grpc_port, "TestbedService port (0: ephemeral)");
  app.add_option("--joint-speed", joint_speed, "rad/s of the joint that moves farthest")
      ->check(CLI::PositiveNumber);
  app.add_option("--watchdog-ms", watchdog_ms,
                 "halt a moving arm (fault 4) after this long without a Modbus request; 0: off")
      ->check(CLI::NonNegativeNumber);
  vgm::TlsOptions tls;
  app.add_option("--tls-cert", tls.cert, "TLS: this server's certificate (PEM)");
  app.add_option("--tls-key", tls.key, "TLS: its private key (PEM)");
  app.add_option("--tls-ca", tls.ca, "TLS: the CA its clients' certificates must chain to");
  if (auto exit = vgm::ParseCommandLine<CLI::ParseError>(app, argc, argv)) return *exit;
  const std::string grpc_listen = host + ":" + std::to_string(grpc_port);
  auto credentials = vgm::MakeServerCredentials(tls, grpc_listen, "--tls-*");
  if (!credentials.ok()) return Fail(credentials.status());

  auto nominal = vgm::ReadNominalSystem(nominal_dir);
  if (!nominal.ok()) return Fail(nominal.status());
  std::optional<vgm::SimulatedTruth> truth;
  if (!truth_dir.empty()) {
    auto read = vgm::SimulatedTruth::Read(truth_dir);
    if (!read.ok()) return Fail(read.status());
    truth.emplace(std::move(*read));
  } else {
    auto sources = vgm::ErrorSources::Parse(errors);
    if (!sources.ok()) return Fail(sources.status().WithContext("--errors"));
    truth.emplace(vgm::SimulatedTruth::Draw(*nominal, *sources, seed));
  }
  auto sim = std::make_shared<vgm::JointSimulator>(
      std::move(*truth), vgm::JointMotionOptions{.joint_speed = joint_speed, .seed = seed});

  auto modbus = vgm::ModbusControllerServer::Start(
      sim, {.host = host, .port = modbus_port, .watchdog_ms = watchdog_ms});
  if (!modbus.ok()) return Fail(modbus.status());

  TestbedServiceImpl service(sim, modbus->get(), seed);
  grpc::ServerBuilder builder;
  int bound_port = 0;
  builder.AddListeningPort(grpc_listen, *credentials, &bound_port);
  builder.SetMaxSendMessageSize(64 << 20);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || bound_port == 0) {
    return Fail(
        vgm::Internal("cannot listen for gRPC on " + host + ":" + std::to_string(grpc_port)));
  }
  std::cout << "vgm-testbed ready modbus=" << host << ":" << (*modbus)->port() << " grpc=" << host
            << ":" << bound_port << " joints=" << sim->NumJoints() << std::endl;

  stop_signals.Wait();
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  return 0;
}
