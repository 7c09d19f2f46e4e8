// What the review client shows, fetched in one place so that the window and the offscreen
// review sheet show the same thing: a stereo pair (decoded and stretched for display), a target
// with its proposals, the timeline and the audit log.
#pragma once

#include <QImage>
#include <list>
#include <map>
#include <mutex>
#include <optional>
#include <tuple>
#include <vector>

#include "vgm/review/ground_api.h"

namespace vgm::review {

// A grey PNG's pixels as a person sees them: 8-bit, stretched so that the 0.5th and 99.5th
// percentiles span black to white (12-bit data in a 16-bit PNG would otherwise look black).
QImage StretchForDisplay(const QImage& raw);

// Decoded images by (plan, pose, camera), least recently used first out: the cache never holds
// more than its capacity, however long the app runs.
class ImageCache {
 public:
  explicit ImageCache(size_t capacity_bytes) : capacity_bytes_(capacity_bytes) {}
  using Key = std::tuple<uint64_t, int, std::string>;
  struct Entry {
    QImage raw;      // as decoded (Grayscale8 or Grayscale16)
    QImage display;  // StretchForDisplay(raw)
  };
  std::optional<Entry> Find(const Key& key);
  void Insert(const Key& key, Entry entry);
  size_t bytes() const;
  size_t size() const;

 private:
  static size_t BytesOf(const Entry& e) {
    return static_cast<size_t>(e.raw.sizeInBytes() + e.display.sizeInBytes());
  }
  mutable std::mutex mutex_;
  size_t capacity_bytes_;
  size_t bytes_ = 0;
  std::list<std::pair<Key, Entry>> entries_;  // most recent first
  std::map<Key, std::list<std::pair<Key, Entry>>::iterator> index_;
};

struct StereoPair {
  uint64_t plan = 0;
  int pose = 0;
  int64_t sol = -1;
  v1::ImageInfo left_info, right_info;
  ImageCache::Entry left, right;
};

// A pair both of whose images were accepted, newest last.
std::vector<std::pair<uint64_t, int>> PairsOf(const std::vector<v1::ImageInfo>& images);

struct ReviewData {
  v1::GroundStatus status;                    // names the caller and their role
  std::vector<v1::ModelResiduals> residuals;  // each current model's, at every sample
  std::vector<v1::ImageInfo> images;          // the newest kImagesShown, and the shown pair's
  std::optional<StereoPair> pair;
  std::vector<v1::Target> targets;  // the newest kTargetsShown, and the selected one
  int64_t targets_total = 0;
  std::optional<v1::Target> target;
  std::vector<v1::Proposal> proposals;  // the target's newest per algorithm, by algorithm
  std::vector<v1::Plan> plans;          // the newest kPlansShown and the target's, by sol
  int64_t plans_total = 0;
  std::vector<v1::AuditEntry> audit;
};

// What the window holds of lists that grow with the mission: the newest of each (and what is
// selected), so that neither memory nor a refresh grows with the sols flown.
constexpr int kAuditShown = 500;            // entries of the audit log
constexpr int kTargetsShown = 200;          // targets in the list
constexpr int kTargetProposalsShown = 200;  // the selected target's newest proposals' plans
constexpr int kSamplesCharted = 1000;       // each model's newest samples in the residual chart
constexpr int kPlansShown = 200;            // plans in the timeline and the residual chart
constexpr int kImagesShown = 400;           // image records: the newest 200 pairs in the pair list

struct LoadRequest {
  int64_t target_id = 0;  // 0: none selected
  // The pair to show; absent: the target's own pair, else the newest.
  std::optional<std::pair<uint64_t, int>> pair;
  bool audit = true;
};

// Fetches everything the views draw; the first failed call is the reply's status.
Reply<ReviewData> LoadReview(GroundApi& api, ImageCache& cache, const LoadRequest& request);

// One image of a pair, from the cache or the server.
Reply<ImageCache::Entry> LoadImage(GroundApi& api, ImageCache& cache, uint64_t plan, int pose,
                                   const std::string& camera);
// Both images of a pair, fetched and decoded at once (each call waits mostly on the network).
Reply<std::pair<ImageCache::Entry, ImageCache::Entry>> LoadImages(GroundApi& api, ImageCache& cache,
                                                                  uint64_t plan, int pose);

}  // namespace vgm::review
