// Exact-time synchronisation of ROS 2 messages (the policy of message_filters' ExactTime): the messages of one
// set -- a stereo pair with its camera_infos, a depth image with its camera_info -- carry the same header stamp.
// Pending sets are kept by stamp, at most `max_pending`; beyond that the oldest incomplete set is dropped. When a
// set completes, pending sets with older stamps are dropped too (they can no longer be newer than the output).
// Not thread-safe: the dispatcher thread alone uses it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <tuple>
#include <utility>

namespace objrec::service {

struct Stamp {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  bool operator<(const Stamp& o) const { return std::tie(sec, nanosec) < std::tie(o.sec, o.nanosec); }
};

template <class Set>
class ExactTimeSync {
 public:
  /// `on_drop(stamp, set)` is called for each set dropped incomplete (for the log).
  ExactTimeSync(std::size_t max_pending, std::function<void(const Stamp&, const Set&)> on_drop)
      : max_pending_(max_pending < 1 ? 1 : max_pending), on_drop_(std::move(on_drop)) {}

  /// Puts a message into the set of `stamp` through `fill(set)`; returns the set once `complete(set)`.
  template <class Fill, class Complete>
  std::optional<Set> add(const Stamp& stamp, Fill&& fill, Complete&& complete) {
    auto it = pending_.try_emplace(stamp).first;
    fill(it->second);
    if (complete(it->second)) {
      std::optional<Set> out(std::move(it->second));
      pending_.erase(it);
      while (!pending_.empty() && pending_.begin()->first < stamp) dropOldest();
      return out;
    }
    while (pending_.size() > max_pending_) dropOldest();
    return std::nullopt;
  }

  std::size_t pending() const { return pending_.size(); }
  std::uint64_t dropped() const { return dropped_; }

 private:
  void dropOldest() {
    auto it = pending_.begin();
    ++dropped_;
    if (on_drop_) on_drop_(it->first, it->second);
    pending_.erase(it);
  }

  std::size_t max_pending_;
  std::function<void(const Stamp&, const Set&)> on_drop_;
  std::map<Stamp, Set> pending_;
  std::uint64_t dropped_ = 0;
};

}  // namespace objrec::service
