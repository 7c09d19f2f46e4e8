#include "vgm/plan/plan_signing.h"

#include <sodium.h>

#include <fstream>
#include <sstream>

namespace vgm {
namespace {

// Domain separation: a signature over a plan can never be taken for one over anything else.
constexpr char kContext[] = "vgm.v1.PlanBody";

void InitSodium() {
  static const bool ok = sodium_init() >= 0;
  VGM_CHECK(ok);
}

std::string SignedBytes(const std::string& body) {
  std::string message(kContext, sizeof(kContext));  // includes the terminating 0
  message += body;
  return message;
}

template <size_t N>
Status WriteKey(const std::string& path, const char* tag, const std::array<uint8_t, N>& key) {
  std::string hex(2 * N + 1, '\0');
  sodium_bin2hex(hex.data(), hex.size(), key.data(), N);
  hex.pop_back();
  std::ofstream out(path, std::ios::trunc);
  if (!out) return InvalidInput("cannot write key file " + path);
  out << tag << ' ' << hex << '\n';
  out.close();
  if (!out) return InvalidInput("cannot write key file " + path);
  return Status::Ok();
}

template <size_t N>
StatusOr<std::array<uint8_t, N>> ReadKey(const std::string& path, const std::string& tag) {
  std::ifstream in(path);
  if (!in) return InvalidInput("cannot read key file " + path);
  std::string line;
  std::getline(in, line);
  std::istringstream words(line);
  std::string got_tag, hex, extra;
  words >> got_tag >> hex >> extra;
  if (got_tag != tag) {
    return InvalidInput(path + ":1: expected '" + tag + " HEX', found '" + got_tag + "'");
  }
  if (hex.size() != 2 * N || !extra.empty()) {
    return InvalidInput(path + ":1: key must be " + std::to_string(2 * N) + " hex digits");
  }
  std::array<uint8_t, N> key{};
  size_t length = 0;
  if (sodium_hex2bin(key.data(), N, hex.data(), hex.size(), nullptr, &length, nullptr) != 0 ||
      length != N) {
    return InvalidInput(path + ":1: key is not hex");
  }
  return key;
}

}  // namespace

KeyPair GenerateKeyPair() {
  InitSodium();
  KeyPair pair;
  crypto_sign_keypair(pair.public_key.data(), pair.secret_key.data());
  return pair;
}

Status WritePublicKey(const std::string& path, const PublicKey& key) {
  return WriteKey(path, "ed25519-public", key);
}
Status WriteSecretKey(const std::string& path, const SecretKey& key) {
  return WriteKey(path, "ed25519-secret", key);
}
StatusOr<PublicKey> ReadPublicKey(const std::string& path) {
  return ReadKey<kPublicKeyBytes>(path, "ed25519-public");
}
StatusOr<SecretKey> ReadSecretKey(const std::string& path) {
  return ReadKey<kSecretKeyBytes>(path, "ed25519-secret");
}

v1::SignedPlan SignPlan(const v1::PlanBody& body, const SecretKey& key) {
  InitSodium();
  v1::SignedPlan plan;
  plan.set_body(body.SerializeAsString());
  const std::string message = SignedBytes(plan.body());
  std::string signature(kSignatureBytes, '\0');
  crypto_sign_detached(reinterpret_cast<unsigned char*>(signature.data()), nullptr,
                       reinterpret_cast<const unsigned char*>(message.data()), message.size(),
                       key.data());
  plan.set_signature(std::move(signature));
  return plan;
}

StatusOr<v1::PlanBody> VerifyPlan(const v1::SignedPlan& plan, const PublicKey& key) {
  InitSodium();
  if (plan.signature().empty()) return InvalidInput("unsigned plan");
  if (plan.signature().size() != kSignatureBytes) {
    return InvalidInput("bad signature: " + std::to_string(plan.signature().size()) +
                        " bytes, Ed25519 has " + std::to_string(kSignatureBytes));
  }
  const std::string message = SignedBytes(plan.body());
  if (crypto_sign_verify_detached(reinterpret_cast<const unsigned char*>(plan.signature().data()),
                                  reinterpret_cast<const unsigned char*>(message.data()),
                                  message.size(), key.data()) != 0) {
    return InvalidInput(
        "bad signature: the plan was not signed by the ground's key or was altered");
  }
  v1::PlanBody body;
  if (!body.ParseFromString(plan.body())) {
    return InvalidInput("malformed plan body (signed, but not a vgm.v1.PlanBody)");
  }
  return body;
}

std::string Sha256Hex(const std::string& bytes) {
  InitSodium();
  std::array<uint8_t, crypto_hash_sha256_BYTES> digest{};
  crypto_hash_sha256(digest.data(), reinterpret_cast<const unsigned char*>(bytes.data()),
                     bytes.size());
  std::string hex(2 * digest.size() + 1, '\0');
  sodium_bin2hex(hex.data(), hex.size(), digest.data(), digest.size());
  hex.pop_back();
  return hex;
}

}  // namespace vgm
