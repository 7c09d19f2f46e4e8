#include "vgm/plan/plan_signing.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace vgm {
namespace {

v1::PlanBody Body() {
  v1::PlanBody body;
  body.set_sequence(7);
  body.set_sol(12);
  body.set_expires_unix_ms(1'800'000'000'000);
  for (double q : {0.1, -0.2, 0.3, 0.0, 1.0}) body.mutable_move()->mutable_target()->add_q_rad(q);
  return body;
}

TEST(PlanSigning, VerifiesWhatWasSigned) {
  const KeyPair keys = GenerateKeyPair();
  const v1::SignedPlan plan = SignPlan(Body(), keys.secret_key);
  EXPECT_EQ(plan.signature().size(), kSignatureBytes);
  auto body = VerifyPlan(plan, keys.public_key);
  ASSERT_TRUE(body.ok()) << body.status().message();
  EXPECT_EQ(body->sequence(), 7u);
  EXPECT_EQ(body->move().target().q_rad(2), 0.3);
}

TEST(PlanSigning, RefusesUnsignedTamperedForeignAndTruncated) {
  const KeyPair keys = GenerateKeyPair();
  v1::SignedPlan plan = SignPlan(Body(), keys.secret_key);

  v1::SignedPlan unsigned_plan = plan;
  unsigned_plan.clear_signature();
  EXPECT_NE(VerifyPlan(unsigned_plan, keys.public_key).status().message().find("unsigned"),
            std::string::npos);

  // Every single-bit change of the body is caught.
  for (size_t byte = 0; byte < plan.body().size(); ++byte) {
    v1::SignedPlan tampered = plan;
    (*tampered.mutable_body())[byte] ^= 0x01;
    EXPECT_NE(VerifyPlan(tampered, keys.public_key).status().message().find("bad signature"),
              std::string::npos)
        << "byte " << byte;
  }
  EXPECT_FALSE(VerifyPlan(plan, GenerateKeyPair().public_key).ok());
  v1::SignedPlan truncated = plan;
  truncated.mutable_signature()->pop_back();
  EXPECT_NE(VerifyPlan(truncated, keys.public_key).status().message().find("63 bytes"),
            std::string::npos);
}

TEST(PlanSigning, IsDeterministic) {
  const KeyPair keys = GenerateKeyPair();
  v1::SignedPlan plan = SignPlan(Body(), keys.secret_key);
  v1::SignedPlan other = SignPlan(Body(), keys.secret_key);
  EXPECT_EQ(plan.signature(), other.signature());  // Ed25519 is deterministic
}

TEST(PlanKeys, FilesRoundTripAndBadFilesNameTheProblem) {
  const auto dir = std::filesystem::path(::testing::TempDir());
  const KeyPair keys = GenerateKeyPair();
  ASSERT_TRUE(WritePublicKey((dir / "k.pub").string(), keys.public_key).ok());
  ASSERT_TRUE(WriteSecretKey((dir / "k.key").string(), keys.secret_key).ok());
  EXPECT_EQ(*ReadPublicKey((dir / "k.pub").string()), keys.public_key);
  EXPECT_EQ(*ReadSecretKey((dir / "k.key").string()), keys.secret_key);
  // A secret key where a public one is expected, and a short key.
  EXPECT_NE(ReadPublicKey((dir / "k.key").string())
                .status()
                .message()
                .find(":1: expected 'ed25519-public HEX'"),
            std::string::npos);
  std::ofstream(dir / "short.pub") << "ed25519-public abcd\n";
  EXPECT_NE(ReadPublicKey((dir / "short.pub").string()).status().message().find("64 hex digits"),
            std::string::npos);
  std::ofstream(dir / "nothex.pub") << "ed25519-public " << std::string(64, 'z') << "\n";
  EXPECT_NE(ReadPublicKey((dir / "nothex.pub").string()).status().message().find("not hex"),
            std::string::npos);
}

}  // namespace
}  // namespace vgm
