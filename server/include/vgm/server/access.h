// Who is calling: a bearer token names a configured user (only its SHA-256 is kept). Refusals
// leave a trace without letting a caller flood it: a known user's refused call and a failed
// authentication are audited and logged, the first few per caller and minute one by one, the
// rest as a count; a peer whose tokens keep failing is refused outright for the rest of the
// minute, so tokens cannot be guessed at the server's speed; and each user has a budget of calls
// per minute, whatever address they call from.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "vgm/server/config.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

struct AccessLimits {
  int64_t window_ms = 60000;
  int audited_per_window = 5;       // refusals per caller recorded one by one, per window
  int failed_auth_per_window = 20;  // failed authentications per peer before it is refused
  int calls_per_window = 3000;      // calls per authenticated user before they are refused
};

class Access {
 public:
  // now_ms: a monotonic clock (tests pass their own).
  Access(std::vector<GroundUser> users, AuditRepository* audit, AccessLimits limits = {},
         std::function<int64_t()> now_ms = {});

  // The user the caller's verified client certificate names (`certificate`: its common name,
  // empty without one), else the user a bearer token names (a certificate that names no user
  // only carried the link). Fails (and is recorded against
  // `peer`, the caller's address without its port) for a certificate or token that names no
  // user, or no credential at all; *locked_out says the peer had too many failures this window:
  // then nothing is even checked.
  std::optional<GroundUser> Authenticate(const std::string& certificate, const std::string& token,
                                         const std::string& peer, bool* locked_out);
  // A known user's call their role does not allow.
  void AuditRefusal(const GroundUser& user, const std::string& message);
  // Counts one call of an authenticated user against their budget for this window: true while
  // within it. A call beyond it is refused (and audited like any refusal, coalesced), and
  // *retry_ms says when the window ends.
  bool Admit(const GroundUser& user, int64_t* retry_ms);

 private:
  struct Window {
    int64_t start_ms = 0;
    int count = 0;  // refusals (or, in calls_, calls) in this window
  };
  // Counts one refusal for `key`; audits it (user, action, detail) while under the per-window
  // allowance, and when a window ends with refusals beyond it, a row with their count.
  void Record(const std::string& key, const std::string& user, const std::string& action,
              const std::string& detail);
  void Write(const std::string& user, const std::string& action, const std::string& detail);

  const std::vector<GroundUser> users_;
  AuditRepository* audit_;
  const AccessLimits limits_;
  const std::function<int64_t()> now_ms_;
  std::mutex mutex_;
  std::map<std::string, Window> refusals_;     // by user or peer
  std::map<std::string, Window> calls_;        // by user
  std::map<std::string, Window> failed_auth_;  // by peer
};

// "ipv4:127.0.0.1:5123" -> "ipv4:127.0.0.1": the caller's host, as gRPC names its peer.
std::string PeerHost(const std::string& peer);

// Why a caller with this certificate name and token (either may be empty) names no user: what
// the audit records and the caller is told.
std::string WhyUnauthenticated(const std::string& certificate, const std::string& token);

}  // namespace vgm
