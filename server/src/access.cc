#include "vgm/server/access.h"

#include <algorithm>
#include <chrono>
#include <iostream>

#include "vgm/plan/plan_signing.h"

namespace vgm {

std::string PeerHost(const std::string& peer) {
  const size_t colon = peer.rfind(':');
  const size_t scheme = peer.find(':');
  return colon != std::string::npos && colon != scheme ? peer.substr(0, colon) : peer;
}

std::string WhyUnauthenticated(const std::string& certificate, const std::string& token) {
  if (!token.empty()) return "unknown token";
  if (!certificate.empty())
    return "certificate '" + certificate + "' names no user and no token was sent";
  return "no credential: present a client certificate or send 'authorization: Bearer TOKEN'";
}

Access::Access(std::vector<GroundUser> users, AuditRepository* audit, AccessLimits limits,
               std::function<int64_t()> now_ms)
    : users_(std::move(users)),
      audit_(audit),
      limits_(limits),
      now_ms_(now_ms ? std::move(now_ms) : [] {
        return std::chrono::duration_cast<std::chrono::milliseconds>(
                   std::chrono::steady_clock::now().time_since_epoch())
            .count();
      }) {}

std::optional<GroundUser> Access::Authenticate(const std::string& certificate,
                                               const std::string& token, const std::string& peer,
                                               bool* locked_out) {
  *locked_out = false;
  {
    std::lock_guard lock(mutex_);
    Window& w = failed_auth_[peer];
    const int64_t now = now_ms_();
    if (now - w.start_ms >= limits_.window_ms) w = {now, 0};
    if (w.count >= limits_.failed_auth_per_window) {
      *locked_out = true;
      ++w.count;
    }
  }
  if (*locked_out) {
    Record("auth " + peer, "-", "unauthenticated",
           "refused without checking the token: too many failed authentications from " + peer);
    return std::nullopt;
  }
  // A verified certificate that names a user is the caller's identity (a token does not
  // override it); one that names no user only carried the link, and a token may name the user.
  if (!certificate.empty()) {
    for (const GroundUser& user : users_) {
      if (user.certificate == certificate) return user;
    }
  }
  if (!token.empty()) {
    const std::string hash = Sha256Hex(token);
    for (const GroundUser& user : users_) {
      if (!user.token_sha256.empty() && user.token_sha256 == hash) return user;
    }
  }
  {
    std::lock_guard lock(mutex_);
    ++failed_auth_[peer].count;
  }
  Record("auth " + peer, "-", "unauthenticated",
         WhyUnauthenticated(certificate, token) + " from " + peer);
  return std::nullopt;
}

bool Access::Admit(const GroundUser& user, int64_t* retry_ms) {
  {
    std::lock_guard lock(mutex_);
    Window& w = calls_[user.name];
    const int64_t now = now_ms_();
    if (now - w.start_ms >= limits_.window_ms) w = {now, 0};
    if (++w.count <= limits_.calls_per_window) return true;
    *retry_ms = w.start_ms + limits_.window_ms - now;
  }
  Record("user " + user.name, user.name, "rate limited",
         "user '" + user.name + "' made more than " + std::to_string(limits_.calls_per_window) +
             " calls in " + std::to_string(limits_.window_ms / 1000) + " s");
  return false;
}

void Access::AuditRefusal(const GroundUser& user, const std::string& message) {
  Record("user " + user.name, user.name, "denied", message);
}

void Access::Record(const std::string& key, const std::string& user, const std::string& action,
                    const std::string& detail) {
  int beyond = 0;  // refusals of the window that just ended, not written one by one
  bool write = false;
  {
    std::lock_guard lock(mutex_);
    Window& w = refusals_[key];
    const int64_t now = now_ms_();
    if (now - w.start_ms >= limits_.window_ms) {
      beyond = std::max(0, w.count - limits_.audited_per_window);
      w = {now, 0};
    }
    write = ++w.count <= limits_.audited_per_window;
  }
  if (beyond > 0) {
    Write(user, action,
          std::to_string(beyond) + " more refusals (" + key + ") in the window before, not " +
              "recorded one by one");
  }
  if (write) Write(user, action, detail);
}

void Access::Write(const std::string& user, const std::string& action, const std::string& detail) {
  std::cerr << "vgm-groundd: " << action << ": " << detail << std::endl;
  // The refusal stands whether or not it could be recorded; a store that refuses is said.
  const Status audited = audit_->Audit(user, action, detail);
  if (!audited.ok()) std::cerr << "vgm-groundd: audit: " << audited.message() << std::endl;
}

}  // namespace vgm
