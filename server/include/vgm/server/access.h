// Who is calling: a bearer token names a configured user (only its SHA-256 is kept); a known
// user's refused call is audited.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "vgm/server/config.h"
#include "vgm/storage/ground_store.h"

namespace vgm {

class Access {
 public:
  Access(std::vector<GroundUser> users, GroundStore* store);
  std::optional<GroundUser> Authenticate(const std::string& token) const;
  void AuditRefusal(const GroundUser& user, const std::string& message);

 private:
  const std::vector<GroundUser> users_;
  GroundStore* store_;
};

}  // namespace vgm
