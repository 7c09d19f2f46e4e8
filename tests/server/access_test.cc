// Access in process: tokens, refusals audited without a flood, a peer locked out.
#include "vgm/server/access.h"

#include <gtest/gtest.h>

#include "ground_parts_fixtures.h"
#include "vgm/plan/plan_signing.h"

namespace vgm {
namespace {

class AccessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = testing::FreshGroundStore();
    ASSERT_NE(store_, nullptr);
    access_ = std::make_unique<Access>(
        std::vector<GroundUser>{{"pat", Role::kPlanner, Sha256Hex("pat-token"), "pat-laptop"},
                                {"val", Role::kViewer, Sha256Hex("val-token"), ""}},
        &store_->audit(), AccessLimits{60000, 5, 20}, [this] { return now_ms_; });
  }
  std::vector<AuditRecord> Audit() {
    return *store_->audit().AuditPage({.after = 0, .limit = 100000});
  }

  int64_t now_ms_ = 1000000;
  std::unique_ptr<GroundStore> store_;
  std::unique_ptr<Access> access_;
};

TEST_F(AccessTest, AKnownTokenNamesItsUserAndAnUnknownOneIsAudited) {
  bool locked = true;
  const auto pat = access_->Authenticate("", "pat-token", "ipv4:10.0.0.7", &locked);
  ASSERT_TRUE(pat.has_value());
  EXPECT_EQ(pat->name, "pat");
  EXPECT_FALSE(locked);
  EXPECT_TRUE(Audit().empty());
  EXPECT_FALSE(access_->Authenticate("", "guess", "ipv4:10.0.0.9", &locked).has_value());
  EXPECT_FALSE(locked);
  const auto audit = Audit();
  ASSERT_EQ(audit.size(), 1u);
  EXPECT_EQ(audit[0].action, "unauthenticated");
  EXPECT_EQ(audit[0].detail, "unknown token from ipv4:10.0.0.9");
}

TEST_F(AccessTest, ManyFailuresLockThePeerOutAndLeaveACountNotAFlood) {
  bool locked = false;
  for (int i = 0; i < 2000; ++i) {
    access_->Authenticate("", "guess " + std::to_string(i), "ipv4:10.0.0.9", &locked);
  }
  EXPECT_TRUE(locked);
  // Even the right token is not checked while the peer is locked out.
  EXPECT_FALSE(access_->Authenticate("", "pat-token", "ipv4:10.0.0.9", &locked).has_value());
  EXPECT_TRUE(locked);
  // Another peer is not.
  EXPECT_TRUE(access_->Authenticate("", "pat-token", "ipv4:10.0.0.1", &locked).has_value());
  EXPECT_EQ(Audit().size(), 5u);  // the first five, one by one
  // A minute later: the count of the rest, and the peer may try again.
  now_ms_ += 60000;
  EXPECT_TRUE(access_->Authenticate("", "pat-token", "ipv4:10.0.0.9", &locked).has_value());
  EXPECT_FALSE(locked);
  access_->Authenticate("", "guess", "ipv4:10.0.0.9", &locked);
  const auto audit = Audit();
  ASSERT_EQ(audit.size(), 7u);
  EXPECT_EQ(audit[5].detail,
            "1996 more refusals (auth ipv4:10.0.0.9) in the window before, not recorded one by "
            "one");
  EXPECT_EQ(audit[6].detail, "unknown token from ipv4:10.0.0.9");
}

TEST_F(AccessTest, AViewersRefusedCallsAreAuditedWithoutAFlood) {
  const GroundUser val{"val", Role::kViewer, "", ""};
  for (int i = 0; i < 1150; ++i) access_->AuditRefusal(val, "user 'val' (viewer) may not approve");
  EXPECT_EQ(Audit().size(), 5u);
}

TEST_F(AccessTest, EachUserHasABudgetOfCallsPerMinuteWhateverTheirAddress) {
  Access access({{"pat", Role::kPlanner, Sha256Hex("pat-token"), ""},
                 {"val", Role::kViewer, Sha256Hex("val-token"), ""}},
                &store_->audit(), AccessLimits{60000, 5, 20, 10}, [this] { return now_ms_; });
  const GroundUser pat{"pat", Role::kPlanner, "", ""};
  const GroundUser val{"val", Role::kViewer, "", ""};
  int64_t retry_ms = 0;
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(access.Admit(pat, &retry_ms)) << i;
  now_ms_ += 15000;
  EXPECT_FALSE(access.Admit(pat, &retry_ms));
  EXPECT_EQ(retry_ms, 45000);
  EXPECT_TRUE(access.Admit(val, &retry_ms));  // another identity keeps its own budget
  for (int i = 0; i < 500; ++i) EXPECT_FALSE(access.Admit(pat, &retry_ms));
  // Refused calls are audited like any refusal: the first few, then their count.
  const auto audit = Audit();
  ASSERT_EQ(audit.size(), 5u);
  EXPECT_EQ(audit[0].action, "rate limited");
  EXPECT_NE(audit[0].detail.find("more than 10 calls in 60 s"), std::string::npos)
      << audit[0].detail;
  now_ms_ += 45000;  // the next minute
  EXPECT_TRUE(access.Admit(pat, &retry_ms));
  now_ms_ += 15000;  // the refusals' own minute (from the first refusal) ends too
  access.AuditRefusal(pat, "one more");  // the count of the window before is written first
  const auto later = Audit();
  ASSERT_GE(later.size(), 6u);
  EXPECT_NE(later[5].detail.find("496 more refusals"), std::string::npos) << later[5].detail;
}

TEST(PeerHost, DropsThePort) {
  EXPECT_EQ(PeerHost("ipv4:127.0.0.1:5123"), "ipv4:127.0.0.1");
  EXPECT_EQ(PeerHost("ipv6:[::1]:5123"), "ipv6:[::1]");
  EXPECT_EQ(PeerHost("unix:/tmp/s"), "unix:/tmp/s");
}

TEST_F(AccessTest, AVerifiedCertificateNamesItsUserAndOutranksAToken) {
  bool locked = true;
  const auto pat = access_->Authenticate("pat-laptop", "", "ipv4:10.0.0.7", &locked);
  ASSERT_TRUE(pat.has_value());
  EXPECT_EQ(pat->name, "pat");
  EXPECT_FALSE(locked);
  // A certificate naming a user outranks another user's token.
  EXPECT_EQ(access_->Authenticate("pat-laptop", "val-token", "ipv4:10.0.0.7", &locked)->name,
            "pat");
  // One that names no user only carried the link: the token names the user, or nothing does.
  EXPECT_EQ(access_->Authenticate("ops", "val-token", "ipv4:10.0.0.8", &locked)->name, "val");
  EXPECT_FALSE(access_->Authenticate("stranger", "", "ipv4:10.0.0.8", &locked));
  const auto audit = Audit();
  ASSERT_FALSE(audit.empty());
  EXPECT_NE(audit.back().detail.find("certificate 'stranger' names no user"), std::string::npos)
      << audit.back().detail;
}

// An audit log that refuses every write (a full disk), in memory: what the repository split lets a
// part be tested against without a database.
class RefusingAuditLog final : public AuditRepository {
 public:
  Status Audit(const std::string&, const std::string& action, const std::string&) override {
    attempts.push_back(action);
    return Internal("ground.db: database or disk is full");
  }
  StatusOr<std::vector<AuditRecord>> AuditPage(const PageRequest&) override {
    return std::vector<AuditRecord>{};
  }
  std::vector<std::string> attempts;
};

TEST(AccessWithoutAnAuditLog, ARefusalStandsWhenItCannotBeRecorded) {
  RefusingAuditLog log;
  Access access({{"pat", Role::kPlanner, Sha256Hex("pat-token"), ""}}, &log,
                AccessLimits{60000, 2, 20}, [] { return int64_t{5}; });
  bool locked = true;
  EXPECT_FALSE(access.Authenticate("", "guess", "ipv4:10.0.0.9", &locked).has_value());
  EXPECT_FALSE(locked);
  // The log's refusal does not turn the refusal into a pass, nor lose the next one.
  EXPECT_FALSE(access.Authenticate("", "guess", "ipv4:10.0.0.9", &locked).has_value());
  EXPECT_EQ(access.Authenticate("", "pat-token", "ipv4:10.0.0.9", &locked)->name, "pat");
  EXPECT_EQ(log.attempts, (std::vector<std::string>{"unauthenticated", "unauthenticated"}));
}

}  // namespace
}  // namespace vgm
