#include "vgm/server/access.h"

#include <iostream>

#include "vgm/plan/plan_signing.h"

namespace vgm {

Access::Access(std::vector<GroundUser> users, GroundStore* store)
    : users_(std::move(users)), store_(store) {}

std::optional<GroundUser> Access::Authenticate(const std::string& token) const {
  if (token.empty()) return std::nullopt;
  const std::string hash = Sha256Hex(token);
  for (const GroundUser& user : users_) {
    if (user.token_sha256 == hash) return user;
  }
  return std::nullopt;
}

void Access::AuditRefusal(const GroundUser& user, const std::string& message) {
  // The refusal stands whether or not it could be recorded; a store that refuses is said.
  const Status audited = store_->Audit(user.name, "denied", message);
  if (!audited.ok()) std::cerr << "vgm-groundd: audit: " << audited.message() << std::endl;
}

}  // namespace vgm
