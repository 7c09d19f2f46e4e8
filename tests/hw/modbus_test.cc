// The §7 controller twin and the Modbus driver. The interoperability half speaks raw Modbus TCP
// frames over a socket (no libmodbus), as any standard client would.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "vgm/hw/modbus_arm_controller.h"
#include "vgm/hw/register_map.h"
#include "vgm/io/dataset.h"
#include "vgm/testbed/joint_simulator.h"
#include "vgm/testbed/modbus_controller_server.h"

namespace vgm {
namespace {

std::shared_ptr<JointSimulator> Simulator(const std::string& errors, double speed) {
  const NominalSystem nominal = *ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/testbed");
  return std::make_shared<JointSimulator>(
      SimulatedTruth::Draw(nominal, *ErrorSources::Parse(errors), 3),
      JointMotionOptions{.joint_speed = speed, .seed = 3});
}

// A minimal Modbus TCP client written from the protocol specification.
class RawModbusClient {
 public:
  explicit RawModbusClient(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~RawModbusClient() { close(fd_); }
  bool connected() const { return connected_; }

  // The response PDU (function code first) to a request PDU.
  std::vector<uint8_t> Request(const std::vector<uint8_t>& pdu) {
    const uint16_t id = ++transaction_;
    std::vector<uint8_t> adu = {uint8_t(id >> 8),
                                uint8_t(id & 0xFF),
                                0,
                                0,
                                uint8_t((pdu.size() + 1) >> 8),
                                uint8_t((pdu.size() + 1) & 0xFF),
                                1};
    adu.insert(adu.end(), pdu.begin(), pdu.end());
    EXPECT_EQ(send(fd_, adu.data(), adu.size(), 0), static_cast<ssize_t>(adu.size()));
    uint8_t header[7];
    if (!ReadAll(header, 7)) return {};
    EXPECT_EQ((header[0] << 8) | header[1], id);
    EXPECT_EQ(header[6], 1);  // unit id echoed
    std::vector<uint8_t> response(size_t((header[4] << 8) | header[5]) - 1);
    if (!ReadAll(response.data(), response.size())) return {};
    return response;
  }

  std::vector<uint16_t> ReadInputs(int address, int count) {
    const auto r = Request({0x04, uint8_t(address >> 8), uint8_t(address), 0, uint8_t(count)});
    std::vector<uint16_t> values;
    if (r.size() != 2 + 2 * size_t(count) || r[0] != 0x04) return values;
    for (int i = 0; i < count; ++i) values.push_back(uint16_t((r[2 + 2 * i] << 8) | r[3 + 2 * i]));
    return values;
  }
  std::vector<uint8_t> WriteRegisters(int address, const std::vector<uint16_t>& values) {
    std::vector<uint8_t> pdu = {0x10, uint8_t(address >> 8),  uint8_t(address),
                                0,    uint8_t(values.size()), uint8_t(2 * values.size())};
    for (uint16_t v : values) {
      pdu.push_back(uint8_t(v >> 8));
      pdu.push_back(uint8_t(v & 0xFF));
    }
    return Request(pdu);
  }

 private:
  bool ReadAll(uint8_t* out, size_t size) {
    size_t got = 0;
    while (got < size) {
      const ssize_t n = recv(fd_, out + got, size - got, 0);
      if (n <= 0) return false;
      got += size_t(n);
    }
    return true;
  }
  int fd_ = -1;
  bool connected_ = false;
  uint16_t transaction_ = 0;
};

std::vector<uint16_t> Targets(const Eigen::VectorXd& q) {
  std::vector<uint16_t> registers(2 * size_t(q.size()));
  for (int i = 0; i < q.size(); ++i) {
    modbus_map::EncodeMicroRad(*modbus_map::ToMicroRad(q[i]), &registers[2 * i]);
  }
  return registers;
}

TEST(RegisterMap, MicroRadiansRoundTripHighWordFirst) {
  uint16_t registers[2];
  modbus_map::EncodeMicroRad(-1, registers);
  EXPECT_EQ(registers[0], 0xFFFF);
  EXPECT_EQ(registers[1], 0xFFFF);
  modbus_map::EncodeMicroRad(0x12345678, registers);
  EXPECT_EQ(registers[0], 0x1234);
  EXPECT_EQ(registers[1], 0x5678);
  for (double q : {-3.141592, -1e-6, 0.0, 2.5, 2147.48}) {
    modbus_map::EncodeMicroRad(*modbus_map::ToMicroRad(q), registers);
    EXPECT_NEAR(modbus_map::DecodeRad(registers), q, 5e-7);
  }
  EXPECT_FALSE(modbus_map::ToMicroRad(2148.0).has_value());
  EXPECT_FALSE(modbus_map::ToMicroRad(std::nan("")).has_value());
}

TEST(JointSimulator, MovesAllJointsAlongOneLineAndArrivesTogether) {
  auto sim = Simulator("none", 1.0);
  Eigen::VectorXd target = sim->truth().stow();
  target[0] += 0.4;
  target[2] -= 0.2;
  sim->Command(ControllerCommand::kMove, 1, target);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const ControllerStatus moving = sim->Status();
  EXPECT_EQ(moving.state, ControllerState::kMoving);
  const Eigen::VectorXd done = moving.q_measured - sim->truth().stow();
  // Joint 3 has covered the same fraction of its way as joint 1.
  EXPECT_NEAR(done[2] / -0.2, done[0] / 0.4, 0.02);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const ControllerStatus arrived = sim->Status();
  EXPECT_EQ(arrived.state, ControllerState::kArrived);
  EXPECT_LT((arrived.q_measured - target).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(sim->moves_started(), 1u);
}

class ControllerServerTest : public ::testing::Test {
 protected:
  void Start(const std::string& errors, double speed, int watchdog_ms = 0) {
    sim_ = Simulator(errors, speed);
    auto server = ModbusControllerServer::Start(sim_, {.port = 0, .watchdog_ms = watchdog_ms});
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = std::move(*server);
  }
  std::shared_ptr<JointSimulator> sim_;
  std::unique_ptr<ModbusControllerServer> server_;
};

TEST_F(ControllerServerTest, AnswersAStandardClientPerTheRegisterMap) {
  ASSERT_NO_FATAL_FAILURE(Start("none", 2.0));
  RawModbusClient client(server_->port());
  ASSERT_TRUE(client.connected());
  const auto head = client.ReadInputs(0, 4);
  ASSERT_EQ(head.size(), 4u);
  EXPECT_EQ(head[0], 0);  // idle
  EXPECT_EQ(head[2], 0);  // no fault
  EXPECT_EQ(head[3], 5);  // joints
  Eigen::VectorXd target = sim_->truth().stow();
  target[1] -= 0.3;
  target[3] += 0.1;
  ASSERT_EQ(client.WriteRegisters(10, Targets(target))[0], 0x10);
  ASSERT_EQ(client.WriteRegisters(0, {1, 77})[0], 0x10);
  EXPECT_EQ(client.ReadInputs(1, 1).at(0), 77);  // sequence accepted
  std::vector<uint16_t> state;
  for (int i = 0; i < 200 && (state = client.ReadInputs(0, 1)).at(0) != 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(state.at(0), 2);  // arrived
  const auto measured = client.ReadInputs(10, 10);
  ASSERT_EQ(measured.size(), 10u);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(modbus_map::DecodeRad(&measured[2 * i]), target[i], 1e-6);
  // A repeated command (same sequence) is the same command: no second motion.
  ASSERT_EQ(client.WriteRegisters(0, {1, 77})[0], 0x10);
  EXPECT_EQ(sim_->moves_started(), 1u);
  EXPECT_EQ(server_->counters().writes, 3u);
}

TEST_F(ControllerServerTest, RefusesBadAddressesLimitsAndCommands) {
  ASSERT_NO_FATAL_FAILURE(Start("none", 2.0));
  RawModbusClient client(server_->port());
  ASSERT_TRUE(client.connected());
  // Past the last joint's registers: Modbus exception 2, illegal data address.
  const auto refused = client.ReadInputs(10 + 2 * 5, 2);
  EXPECT_TRUE(refused.empty());
  const auto exception = client.Request({0x04, 0, 20, 0, 2});
  ASSERT_EQ(exception.size(), 2u);
  EXPECT_EQ(exception[0], 0x84);
  EXPECT_EQ(exception[1], 0x02);
  // A target beyond joint 2's limit: fault 1 before any motion.
  Eigen::VectorXd beyond = sim_->truth().stow();
  beyond[1] = sim_->truth().truth().arm.joints[1].max + 0.1;
  client.WriteRegisters(10, Targets(beyond));
  client.WriteRegisters(0, {1, 1});
  auto head = client.ReadInputs(0, 3);
  EXPECT_EQ(head.at(0), 3);
  EXPECT_EQ(head.at(2), 1);
  EXPECT_EQ(sim_->moves_started(), 0u);
  client.WriteRegisters(0, {3, 2});  // clear fault
  EXPECT_EQ(client.ReadInputs(0, 3).at(2), 0);
  client.WriteRegisters(0, {9, 3});  // no such command
  head = client.ReadInputs(0, 3);
  EXPECT_EQ(head.at(0), 3);
  EXPECT_EQ(head.at(2), 3);
}

// A stop acts whatever the sequence register holds: written to register 0 alone (the sequence
// still the move's), or with the move's own sequence.
TEST_F(ControllerServerTest, AStopIsObeyedWhateverTheSequenceRegisterSays) {
  ASSERT_NO_FATAL_FAILURE(Start("none", 0.2));
  RawModbusClient client(server_->port());
  for (const std::vector<uint16_t>& stop : {std::vector<uint16_t>{2}, {2, 5}}) {
    SCOPED_TRACE(stop.size());
    Eigen::VectorXd target = sim_->truth().stow();
    target[0] += stop.size() == 1 ? 0.8 : -0.8;  // seconds of motion
    client.WriteRegisters(10, Targets(target));
    client.WriteRegisters(0, {1, 5});
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    ASSERT_EQ(client.ReadInputs(0, 1).at(0), 1);  // moving
    client.WriteRegisters(0, stop);
    const double at_stop = sim_->Status().q_measured[0];
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(client.ReadInputs(0, 1).at(0), 0);  // idle
    EXPECT_NEAR(sim_->Status().q_measured[0], at_stop, 0.02);
    client.WriteRegisters(0, {0, 6});  // a fresh sequence for the next move
  }
}

TEST_F(ControllerServerTest, WatchdogHaltsAMovingArmWhenClientsFallSilent) {
  ASSERT_NO_FATAL_FAILURE(Start("none", 0.1, 200));
  RawModbusClient client(server_->port());
  Eigen::VectorXd target = sim_->truth().stow();
  target[0] += 1.0;  // 10 s of motion
  client.WriteRegisters(10, Targets(target));
  client.WriteRegisters(0, {1, 1});
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const ControllerStatus status = sim_->Status();
  EXPECT_EQ(status.state, ControllerState::kFault);
  EXPECT_EQ(status.fault, ControllerFault::kEstop);
  EXPECT_LT(status.q_measured[0] - sim_->truth().stow()[0], 0.1);
}

TEST_F(ControllerServerTest, DriverMovesReadsAndStops) {
  ASSERT_NO_FATAL_FAILURE(Start("all", 0.5));
  auto controller = ConnectModbusArmController({.host = "127.0.0.1", .port = server_->port()}, 5);
  ASSERT_TRUE(controller.ok()) << controller.status().message();
  Eigen::VectorXd target = sim_->truth().stow();
  target[1] -= 0.5;
  ASSERT_TRUE((*controller)->Move(target, 10).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE((*controller)->Stop(11).ok());
  auto stopped = (*controller)->ReadStatus();
  ASSERT_TRUE(stopped.ok());
  EXPECT_EQ(stopped->state, ControllerState::kIdle);
  EXPECT_EQ(stopped->sequence, 11);
  // Encoder readings quantised to the truth's step, then to the register's micro-radian.
  const double step = sim_->truth().parameters().encoder_step_rad;
  ASSERT_GT(step, 0);
  for (int i = 0; i < 5; ++i) {
    const double units = stopped->q_measured[i] / step;
    EXPECT_NEAR(units, std::round(units), (0.5e-6 + 1e-12) / step);
  }
  EXPECT_GT(std::abs(stopped->q_measured[1] - target[1]), 0.2);  // stopped short
}

TEST_F(ControllerServerTest, DriverRefusesAWrongJointCount) {
  ASSERT_NO_FATAL_FAILURE(Start("none", 1.0));
  auto controller = ConnectModbusArmController({.host = "127.0.0.1", .port = server_->port()}, 6);
  ASSERT_FALSE(controller.ok());
  EXPECT_NE(controller.status().message().find("the controller has 5 joints, the arm model 6"),
            std::string::npos)
      << controller.status().message();
}

TEST_F(ControllerServerTest, DriverFailsBoundedWhenTheLinkDropsAndRecoversAfter) {
  ASSERT_NO_FATAL_FAILURE(Start("none", 1.0));
  auto controller = ConnectModbusArmController({.host = "127.0.0.1",
                                                .port = server_->port(),
                                                .response_timeout_ms = 200,
                                                .retries = 2,
                                                .reconnect_delay_ms = 50},
                                               5);
  ASSERT_TRUE(controller.ok());
  server_->DropLink(1500);
  const auto start = std::chrono::steady_clock::now();
  auto lost = (*controller)->ReadStatus();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(lost.ok());
  EXPECT_NE(lost.status().message().find("after 3 attempts"), std::string::npos)
      << lost.status().message();
  EXPECT_LT(elapsed_s, 1.4);  // three attempts of at most 200 ms each, plus two 50 ms pauses
  std::this_thread::sleep_for(std::chrono::milliseconds(1600));
  EXPECT_TRUE((*controller)->ReadStatus().ok());  // reconnects on the next call
}

TEST(ModbusArmController, UnreachableControllerIsAStatusNamingTheAddress) {
  // A port nobody listens on: bind one, learn its number, close it.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  const int port = ntohs(address.sin_port);
  close(fd);
  auto controller = ConnectModbusArmController({.host = "127.0.0.1", .port = port}, 5);
  ASSERT_FALSE(controller.ok());
  EXPECT_NE(controller.status().message().find("127.0.0.1:" + std::to_string(port)),
            std::string::npos)
      << controller.status().message();
}

}  // namespace
}  // namespace vgm
