// Signing and verifying plans with Ed25519 (libsodium). The ground holds the secret key; the
// daemon holds only the public key, so nothing on the rover can make a plan it would accept.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "vgm/common/status.h"
#include "vgm/v1/rover.pb.h"

namespace vgm {

inline constexpr size_t kPublicKeyBytes = 32;
inline constexpr size_t kSecretKeyBytes = 64;
inline constexpr size_t kSignatureBytes = 64;

using PublicKey = std::array<uint8_t, kPublicKeyBytes>;
using SecretKey = std::array<uint8_t, kSecretKeyBytes>;

struct KeyPair {
  PublicKey public_key;
  SecretKey secret_key;
};

KeyPair GenerateKeyPair();

// Key files hold the key as one line of lowercase hex ("ed25519-public HEX" or
// "ed25519-secret HEX"), so they can be read and compared by people.
Status WritePublicKey(const std::string& path, const PublicKey& key);
Status WriteSecretKey(const std::string& path, const SecretKey& key);
StatusOr<PublicKey> ReadPublicKey(const std::string& path);
StatusOr<SecretKey> ReadSecretKey(const std::string& path);

// Serializes body and signs those bytes.
v1::SignedPlan SignPlan(const v1::PlanBody& body, const SecretKey& key);

// The body of a plan whose signature verifies under key; kInvalidInput naming what is wrong
// ("unsigned", "bad signature", "malformed body") otherwise.
StatusOr<v1::PlanBody> VerifyPlan(const v1::SignedPlan& plan, const PublicKey& key);

// Lowercase hex SHA-256 of bytes: the downlinked images' checksum and the users' token hashes.
std::string Sha256Hex(const std::string& bytes);

}  // namespace vgm
