// vgm-groundd: the ground server. Stores the downlink in ground.db, detects, fits, proposes,
// and signs and uplinks what rover planners approve; serves vgm.v1.GroundService.
//
// `vgm-groundd CONFIG --backup FILE` copies its database, even while a server runs on it.
// `vgm-groundd CONFIG --keygen` creates the ground's Ed25519 key pair (the public half goes to
// the rover's configuration) and exits. Otherwise it prints one line when ready:
// "vgm-groundd ready grpc=HOST:PORT".
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "vgm/common/command_line.h"
#include "vgm/common/stop_signals.h"
#include "vgm/imaging/fiducial.h"
#include "vgm/io/grid.h"
#include "vgm/rpc/health.h"
#include "vgm/rpc/serve.h"
#include "vgm/rpc/tls.h"
#include "vgm/server/ground.h"
#include "vgm/server/ground_service.h"
#include "vgm/storage/ground_store.h"

namespace {

int Fail(const vgm::Status& status) {
  std::cerr << "vgm-groundd: " << status.message() << "\n";
  return vgm::ExitCode(status);
}

vgm::Status KeyGen(const vgm::GroundConfig& config) {
  namespace fs = std::filesystem;
  for (const std::string& path : {config.secret_key, config.public_key}) {
    if (fs::exists(path)) return vgm::InvalidInput(path + ": exists; not overwriting a key");
  }
  const vgm::KeyPair keys = vgm::GenerateKeyPair();
  VGM_RETURN_IF_ERROR(vgm::WriteSecretKey(config.secret_key, keys.secret_key));
  fs::permissions(config.secret_key, fs::perms::owner_read | fs::perms::owner_write,
                  fs::perm_options::replace);
  return vgm::WritePublicKey(config.public_key, keys.public_key);
}

// The calibration sweep: each grid point with the plate turned toward the cameras, from the
// middle of the joint ranges (the paper's Section 3.1.1).
vgm::StatusOr<std::vector<Eigen::VectorXd>> CalibrationPoses(const vgm::GroundConfig& config,
                                                             const vgm::NominalSystem& nominal) {
  VGM_ASSIGN_OR_RETURN(const std::vector<Eigen::Vector3d> grid,
                       vgm::ReadGrid(config.calibration.grid));
  const vgm::DhChain chain(nominal.arm);
  const Eigen::Vector3d p_cameras_Rover = 0.5 * (nominal.left.c + nominal.right.c);
  std::vector<Eigen::VectorXd> poses;
  for (size_t i = 0; i < grid.size(); ++i) {
    auto q = vgm::SolvePresenting(chain, grid[i], p_cameras_Rover, chain.MidRange());
    if (!q.ok()) {
      return q.status().WithContext(config.calibration.grid + ": point " + std::to_string(i + 1));
    }
    poses.push_back(*q);
  }
  return poses;
}

}  // namespace

int main(int argc, char** argv) {
  vgm::StopSignals stop_signals;  // before any thread exists
  CLI::App app{"vgm-groundd: the ground server (docs/ground.md)"};
  std::string config_path;
  bool keygen = false;
  std::string backup;
  app.add_option("config", config_path, "the server's configuration (JSON)")->required();
  app.add_flag("--keygen", keygen, "create the signing key pair named in the configuration, exit");
  app.add_option("--backup", backup,
                 "copy the configuration's database to this new file (safe while a server runs "
                 "on it: a consistent snapshot, integrity-checked), exit")
      ->excludes("--keygen");
  if (auto exit = vgm::ParseCommandLine<CLI::ParseError>(app, argc, argv)) return *exit;

  auto config = vgm::ReadGroundConfig(config_path);
  if (!config.ok()) return Fail(config.status());
  if (keygen) {
    if (auto made = KeyGen(*config); !made.ok()) return Fail(made);
    std::cout << "vgm-groundd: wrote " << config->secret_key << " and " << config->public_key
              << std::endl;
    return 0;
  }
  if (!backup.empty()) {
    auto store = vgm::GroundStore::Open(config->database);
    if (!store.ok()) return Fail(store.status());
    const auto pages = (*store)->Backup(backup);
    if (!pages.ok()) return Fail(pages.status());
    std::cout << "vgm-groundd: backed up " << config->database << " to " << backup << " (" << *pages
              << " pages, integrity ok)" << std::endl;
    return 0;
  }
  auto nominal = vgm::ReadNominalSystem(config->nominal);
  if (!nominal.ok()) return Fail(nominal.status());
  auto key = vgm::ReadSecretKey(config->secret_key);
  if (!key.ok()) {
    return Fail(key.status().WithContext("the signing key (create it with --keygen)"));
  }
  auto poses = CalibrationPoses(*config, *nominal);
  if (!poses.ok()) return Fail(poses.status());
  auto server_credentials = vgm::MakeServerCredentials(config->tls, config->listen, "tls");
  if (!server_credentials.ok()) return Fail(server_credentials.status());
  auto rover_credentials =
      vgm::MakeChannelCredentials(config->rover_tls, config->rover, "rover_tls");
  if (!rover_credentials.ok()) return Fail(rover_credentials.status());
  auto store = vgm::GroundStore::Open(config->database);
  if (!store.ok()) return Fail(store.status());

  // The ground's parts, each with one job, wired here and nowhere else.
  vgm::GroundStore* db = store->get();
  const std::unique_ptr<vgm::RoverLink> link = vgm::ConnectRoverLink(
      config->rover, *rover_credentials, config->rpc_timeout_ms, config->downlink.timeout_ms);
  vgm::RoverWatch watch;
  vgm::DownlinkIntake intake(&db->downlink(), link.get(), config->downlink);
  vgm::Observer observer(&db->observations(), *nominal, config->detector.radius_px,
                         config->detector.sigma_px);
  vgm::FitOptions fit;
  fit.sigma_px = config->detector.sigma_px;
  vgm::ModelBank bank(&db->observations(), &db->models(), &db->plans(), *nominal,
                      config->algorithms, fit);
  vgm::Targeting targeting(&db->observations(), &db->targets(), *nominal, config->stereo_match);
  vgm::Planner planner(&db->downlink(), &db->observations(), &db->targets(), &db->plans(), &bank,
                       link.get(), &watch, *key, std::move(*poses),
                       {.plan_lifetime_s = config->plan_lifetime_s,
                        .approval_window_sols = config->approval_window_sols,
                        .rover_id = config->rover_id});
  vgm::Views views(&db->downlink(), &db->observations(), &db->targets(), &db->plans(), &db->audit(),
                   *nominal, &bank, &watch);
  vgm::Access access(config->users, &db->audit(),
                     {.calls_per_window = config->calls_per_minute_per_user});
  vgm::Ground ground(link.get(), &watch, &intake, &observer, &bank, &planner,
                     config->downlink.poll_ms);
  if (auto started = ground.Start(); !started.ok()) return Fail(started);

  vgm::HeavyWork heavy(config->heavy_work_slots > 0 ? config->heavy_work_slots
                                                    : vgm::HeavyWork::DefaultSlots());
  vgm::GroundServiceImpl service(&access, &targeting, &planner, &views, &ground, &heavy);
  auto serving = vgm::Serve(config->listen, &service, *server_credentials);
  if (!serving.ok()) return Fail(serving.status());
  vgm::HealthReporter health(
      serving->server->GetHealthCheckService(), [db] { return db->ProbeWritable(); },
      vgm::kHealthProbeMs, "vgm-groundd");
  std::cout << "vgm-groundd ready grpc=" << serving->address << std::endl;

  stop_signals.Wait();
  serving->server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  ground.Shutdown();
  return 0;
}
