// vgm-roverd: the rover daemon. Owns the arm controller (Modbus TCP) and the stereo cameras,
// executes at most one signed, checked plan per sol, and serves vgm.v1.RoverService.
//
// Prints one line when ready: "vgm-roverd ready grpc=HOST:PORT sol=N".
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "rover_service.h"
#include "vgm/common/command_line.h"
#include "vgm/common/stop_signals.h"
#include "vgm/rover/rover.h"
#include "vgm/rpc/health.h"
#include "vgm/rpc/serve.h"
#include "vgm/rpc/tls.h"

namespace {

int Fail(const vgm::Status& status) {
  std::cerr << "vgm-roverd: " << status.message() << "\n";
  return vgm::ExitCode(status);
}

}  // namespace

int main(int argc, char** argv) {
  vgm::StopSignals stop_signals;  // before any thread exists
  CLI::App app{"vgm-roverd: the rover daemon (docs/rover.md)"};
  std::string config_path;
  app.add_option("config", config_path, "the daemon's configuration (JSON)")->required();
  if (auto exit = vgm::ParseCommandLine<CLI::ParseError>(app, argc, argv)) return *exit;

  auto config = vgm::ReadRoverConfig(config_path);
  if (!config.ok()) return Fail(config.status());
  auto arm = vgm::ReadArmModel(config->arm_model);
  if (!arm.ok()) return Fail(arm.status());
  auto key = vgm::ReadPublicKey(config->ground_public_key);
  if (!key.ok()) return Fail(key.status());
  auto server_credentials = vgm::MakeServerCredentials(config->tls, config->listen, "tls");
  if (!server_credentials.ok()) return Fail(server_credentials.status());
  auto store = vgm::RoverStore::Open(config->database);
  if (!store.ok()) return Fail(store.status());
  auto clock = vgm::MakeSolClock(config->sol, **store);
  if (!clock.ok()) return Fail(clock.status());

  std::unique_ptr<vgm::StereoCamera> camera;
  if (config->camera.kind == "testbed") {
    auto credentials =
        vgm::MakeChannelCredentials(config->camera.tls, config->camera.address, "camera.tls");
    if (!credentials.ok()) return Fail(credentials.status());
    camera = vgm::MakeTestbedStereoCamera(config->camera.address, *credentials,
                                          config->camera.timeout_ms);
  } else {
    const std::string module =
        config->camera.module.empty() ? VGM_VIDEO_CAPTURE_MODULE : config->camera.module;
    auto opened = vgm::LoadVideoCaptureStereoCamera(
        module, {config->camera.left, config->camera.right, config->camera.backend});
    if (!opened.ok()) return Fail(opened.status());
    camera = std::move(*opened);
  }
  const vgm::ModbusOptions modbus = config->modbus;
  const int joints = arm->NumJoints();
  vgm::ControllerFactory connect = [modbus, joints] {
    return vgm::ConnectModbusArmController(modbus, joints);
  };

  vgm::RoverStore* db = store->get();  // the rover owns it, and outlives the health reporter
  vgm::Rover rover(*config, vgm::DhChain(*arm), std::move(*store), connect, std::move(camera), *key,
                   std::move(*clock));
  if (auto started = rover.Start(); !started.ok()) return Fail(started);

  vgm::RoverServiceImpl service(&rover);
  auto serving = vgm::Serve(config->listen, &service, *server_credentials);
  if (!serving.ok()) return Fail(serving.status());
  vgm::HealthReporter health(
      serving->server->GetHealthCheckService(), [db] { return db->ProbeWritable(); },
      vgm::kHealthProbeMs, "vgm-roverd");
  std::cout << "vgm-roverd ready grpc=" << serving->address << " sol=" << rover.GetStatus().sol()
            << std::endl;

  stop_signals.Wait();
  serving->server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  rover.Shutdown();
  return 0;
}
