// Downlink intake: pulls the rover's outbox into ground.db after the stored cursor, in batches,
// checking every image against the rover's stated SHA-256. A damaged image (cut short, a chunk
// out of place, a checksum mismatch) ends the pull and is fetched again on the next one, up to
// kMaxImageAttempts, after which it is kept as refused; an image that arrives whole but does not
// decode is refused at once (fetching it again cannot help).
#pragma once

#include <map>

#include "vgm/server/config.h"
#include "vgm/server/rover_link.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

class DownlinkIntake {
 public:
  static constexpr int kMaxImageAttempts = 3;

  DownlinkIntake(DownlinkRepository* downlink, RoverLink* link, GroundConfig::Downlink config);

  struct Pulled {
    int records = 0;  // committed this pull
    int images = 0;
  };
  // What was committed is in `pulled` whatever the result.
  Status Pull(Pulled* pulled);

 private:
  DownlinkRepository* downlink_;
  RoverLink* link_;
  const GroundConfig::Downlink config_;
  std::map<uint64_t, int> damaged_attempts_;  // by cursor
};

}  // namespace vgm
