#include "vgm/review/review_data.h"

#include <algorithm>
#include <future>
#include <set>

namespace vgm::review {

QImage StretchForDisplay(const QImage& raw) {
  const bool wide = raw.format() == QImage::Format_Grayscale16;
  const QImage grey = wide ? raw : raw.convertToFormat(QImage::Format_Grayscale8);
  const int levels = wide ? 65536 : 256;
  std::vector<int64_t> histogram(static_cast<size_t>(levels), 0);
  for (int y = 0; y < grey.height(); ++y) {
    if (wide) {
      const auto* row = reinterpret_cast<const quint16*>(grey.constScanLine(y));
      for (int x = 0; x < grey.width(); ++x) ++histogram[row[x]];
    } else {
      const uchar* row = grey.constScanLine(y);
      for (int x = 0; x < grey.width(); ++x) ++histogram[row[x]];
    }
  }
  const int64_t n = int64_t{grey.width()} * grey.height();
  int lo = 0, hi = levels - 1;
  int64_t seen = 0;
  for (int i = 0; i < levels; ++i) {
    seen += histogram[static_cast<size_t>(i)];
    if (seen * 200 >= n) {  // 0.5 %
      lo = i;
      break;
    }
  }
  seen = 0;
  for (int i = levels - 1; i >= 0; --i) {
    seen += histogram[static_cast<size_t>(i)];
    if (seen * 200 >= n) {
      hi = i;
      break;
    }
  }
  if (hi <= lo) hi = lo + 1;
  std::vector<uchar> lut(static_cast<size_t>(levels));
  for (int i = 0; i < levels; ++i) {
    const double t = std::clamp((i - lo) / static_cast<double>(hi - lo), 0.0, 1.0);
    lut[static_cast<size_t>(i)] = static_cast<uchar>(std::lround(255 * t));
  }
  QImage out(grey.width(), grey.height(), QImage::Format_Grayscale8);
  for (int y = 0; y < grey.height(); ++y) {
    uchar* dst = out.scanLine(y);
    if (wide) {
      const auto* row = reinterpret_cast<const quint16*>(grey.constScanLine(y));
      for (int x = 0; x < grey.width(); ++x) dst[x] = lut[row[x]];
    } else {
      const uchar* row = grey.constScanLine(y);
      for (int x = 0; x < grey.width(); ++x) dst[x] = lut[row[x]];
    }
  }
  return out;
}

std::optional<ImageCache::Entry> ImageCache::Find(const Key& key) {
  std::lock_guard lock(mutex_);
  const auto it = index_.find(key);
  if (it == index_.end()) return std::nullopt;
  entries_.splice(entries_.begin(), entries_, it->second);
  return it->second->second;
}

void ImageCache::Insert(const Key& key, Entry entry) {
  std::lock_guard lock(mutex_);
  if (const auto it = index_.find(key); it != index_.end()) {
    bytes_ -= BytesOf(it->second->second);
    entries_.erase(it->second);
    index_.erase(it);
  }
  bytes_ += BytesOf(entry);
  entries_.emplace_front(key, std::move(entry));
  index_[key] = entries_.begin();
  // The newest entry stays even when it alone is over capacity: it is on the screen.
  while (bytes_ > capacity_bytes_ && entries_.size() > 1) {
    bytes_ -= BytesOf(entries_.back().second);
    index_.erase(entries_.back().first);
    entries_.pop_back();
  }
}

size_t ImageCache::bytes() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

size_t ImageCache::size() const {
  std::lock_guard lock(mutex_);
  return entries_.size();
}

std::vector<std::pair<uint64_t, int>> PairsOf(const std::vector<v1::ImageInfo>& images) {
  std::map<std::pair<uint64_t, int>, int> ok_cameras;
  std::map<std::pair<uint64_t, int>, int64_t> newest_id;
  for (const v1::ImageInfo& i : images) {
    const std::pair key{i.plan(), i.pose()};
    if (i.ok()) ++ok_cameras[key];
    newest_id[key] = std::max(newest_id[key], i.id());
  }
  std::vector<std::pair<int64_t, std::pair<uint64_t, int>>> pairs;
  for (const auto& [key, count] : ok_cameras) {
    if (count == 2) pairs.push_back({newest_id[key], key});
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::pair<uint64_t, int>> out;
  for (const auto& p : pairs) out.push_back(p.second);
  return out;
}

Reply<ImageCache::Entry> LoadImage(GroundApi& api, ImageCache& cache, uint64_t plan, int pose,
                                   const std::string& camera) {
  Reply<ImageCache::Entry> r;
  const ImageCache::Key key{plan, pose, camera};
  if (auto hit = cache.Find(key)) {
    r.value = *hit;
    return r;
  }
  const Reply<std::string> png = api.FetchImage(plan, pose, camera);
  if (!png.ok()) {
    r.status = png.status;
    return r;
  }
  QImage raw;
  if (!raw.loadFromData(reinterpret_cast<const uchar*>(png.value.data()),
                        static_cast<int>(png.value.size()), "PNG")) {
    r.status = {grpc::StatusCode::DATA_LOSS, "the " + camera + " image of plan " +
                                                 std::to_string(plan) + " pose " +
                                                 std::to_string(pose) + " is not a readable PNG"};
    return r;
  }
  if (raw.format() != QImage::Format_Grayscale16)
    raw = raw.convertToFormat(QImage::Format_Grayscale8);
  r.value = {raw, StretchForDisplay(raw)};
  cache.Insert(key, r.value);
  return r;
}

Reply<std::pair<ImageCache::Entry, ImageCache::Entry>> LoadImages(GroundApi& api, ImageCache& cache,
                                                                  uint64_t plan, int pose) {
  auto right =
      std::async(std::launch::async, [&] { return LoadImage(api, cache, plan, pose, "right"); });
  Reply<ImageCache::Entry> left = LoadImage(api, cache, plan, pose, "left");
  Reply<ImageCache::Entry> right_image = right.get();
  Reply<std::pair<ImageCache::Entry, ImageCache::Entry>> r;
  r.status = !left.ok() ? left.status : right_image.status;
  if (r.ok()) r.value = {std::move(left.value), std::move(right_image.value)};
  return r;
}

Reply<ReviewData> LoadReview(GroundApi& api, ImageCache& cache, const LoadRequest& request) {
  Reply<ReviewData> r;
  ReviewData& d = r.value;
  const auto fail = [&](const grpc::Status& status) {
    r.status = status;
    return r;
  };
  auto status = api.Status();
  if (!status.ok()) return fail(status.status);
  d.status = status.value;
  auto residuals = api.ModelResiduals(kSamplesCharted);
  if (!residuals.ok()) return fail(residuals.status);
  d.residuals.assign(residuals.value.models().begin(), residuals.value.models().end());
  v1::ListTargetsRequest newest_targets;
  newest_targets.set_limit(kTargetsShown);
  newest_targets.set_newest(true);
  auto targets = api.Targets(newest_targets);
  if (!targets.ok()) return fail(targets.status);
  d.targets.assign(targets.value.targets().begin(), targets.value.targets().end());
  d.targets_total = targets.value.total();
  if (request.target_id != 0) {
    for (const v1::Target& t : d.targets) {
      if (t.id() == request.target_id) d.target = t;
    }
    if (!d.target) {  // older than the newest: the page of one, after the id before it
      v1::ListTargetsRequest one;
      one.set_after_id(request.target_id - 1);
      one.set_limit(1);
      auto older = api.Targets(one);
      if (!older.ok()) return fail(older.status);
      if (older.value.targets_size() == 1 && older.value.targets(0).id() == request.target_id) {
        d.target = older.value.targets(0);
        d.targets.insert(d.targets.begin(), *d.target);
      }
    }
    if (!d.target) {
      return fail({grpc::StatusCode::NOT_FOUND, "no target " + std::to_string(request.target_id)});
    }
    auto proposals = api.Proposals(request.target_id);
    if (!proposals.ok()) return fail(proposals.status);
    std::map<std::string, v1::Proposal> newest;
    for (const v1::Proposal& p : proposals.value.proposals()) {
      auto& slot = newest[p.algorithm()];
      if (p.id() > slot.id()) slot = p;
    }
    for (auto& [name, p] : newest) d.proposals.push_back(p);
  }
  auto images = api.NewestImages(kImagesShown);
  if (!images.ok()) return fail(images.status);
  d.images = std::move(images.value);
  std::optional<std::pair<uint64_t, int>> pair = request.pair;
  if (!pair && d.target && d.target->image_plan() != 0) {
    pair = std::pair{d.target->image_plan(), d.target->image_pose()};
  }
  if (pair && std::none_of(d.images.begin(), d.images.end(),
                           [&](const v1::ImageInfo& i) { return i.plan() == pair->first; })) {
    auto older = api.Images(pair->first);  // an older pair's records
    if (!older.ok()) return fail(older.status);
    d.images.insert(d.images.begin(), older.value.begin(), older.value.end());
  }
  const auto pairs = PairsOf(d.images);
  if (!pair && !pairs.empty()) pair = pairs.back();
  if (pair) {
    StereoPair p;
    p.plan = pair->first;
    p.pose = pair->second;
    for (const v1::ImageInfo& i : d.images) {
      if (i.plan() != p.plan || i.pose() != p.pose) continue;
      (i.camera() == "left" ? p.left_info : p.right_info) = i;
      p.sol = i.sol();
    }
    auto loaded = LoadImages(api, cache, p.plan, p.pose);
    if (!loaded.ok()) return fail(loaded.status);
    p.left = std::move(loaded.value.first);
    p.right = std::move(loaded.value.second);
    d.pair = std::move(p);
  }
  v1::TimelineRequest newest_plans;
  newest_plans.set_limit(kPlansShown);
  newest_plans.set_newest(true);
  auto timeline = api.Timeline(newest_plans);
  if (!timeline.ok()) return fail(timeline.status);
  d.plans.assign(timeline.value.plans().begin(), timeline.value.plans().end());
  d.plans_total = timeline.value.total();
  if (d.target) {  // the target's own plans, however old (those of its newest proposals)
    auto history = api.History(d.target->id(), kTargetProposalsShown);
    if (!history.ok()) return fail(history.status);
    std::set<uint64_t> shown;
    for (const v1::Plan& p : d.plans) shown.insert(p.sequence());
    for (const v1::Plan& p : history.value.plans()) {
      if (!shown.count(p.sequence())) d.plans.push_back(p);
    }
  }
  std::sort(d.plans.begin(), d.plans.end(), [](const v1::Plan& a, const v1::Plan& b) {
    return std::pair{a.sol(), a.sequence()} < std::pair{b.sol(), b.sequence()};
  });
  if (request.audit) {
    auto audit = api.AuditNewest(kAuditShown);
    if (!audit.ok()) return fail(audit.status);
    d.audit.assign(audit.value.entries().begin(), audit.value.entries().end());
  }
  return r;
}

}  // namespace vgm::review
