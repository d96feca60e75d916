// Exact-time synchronisation of ROS 2 messages (the policy of message_filters' ExactTime): the messages of one
// set -- a stereo pair with its camera_infos, a depth image with its camera_info -- carry the same header stamp.
// Pending sets are kept by stamp, at most `max_pending`; beyond that the oldest incomplete set is dropped. When a
// set completes, pending sets with older stamps are dropped too (they can no longer be newer than the output).
// A set that is incomplete but usable (a depth image whose optional intensity never came) is handed out instead
// of being dropped. Not thread-safe: the dispatcher thread alone uses it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <tuple>
#include <utility>
#include <vector>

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

  /// Puts a message into the set of `stamp` through `fill(set)`. Returns the sets ready for use, oldest first:
  /// this one once `complete(set)`, and those pushed out while incomplete for which `usable(set)` holds.
  template <class Fill, class Complete, class Usable>
  std::vector<Set> add(const Stamp& stamp, Fill&& fill, Complete&& complete, Usable&& usable) {
    std::vector<Set> out;
    auto it = pending_.try_emplace(stamp).first;
    fill(it->second);
    if (complete(it->second)) {
      Set done = std::move(it->second);
      pending_.erase(it);
      while (!pending_.empty() && pending_.begin()->first < stamp) pushOutOldest(usable, out);
      out.push_back(std::move(done));
      return out;
    }
    while (pending_.size() > max_pending_) pushOutOldest(usable, out);
    return out;
  }

  std::size_t pending() const { return pending_.size(); }

 private:
  template <class Usable>
  void pushOutOldest(Usable&& usable, std::vector<Set>& out) {
    auto it = pending_.begin();
    if (usable(it->second)) {
      out.push_back(std::move(it->second));
    } else if (on_drop_) {
      on_drop_(it->first, it->second);
    }
    pending_.erase(it);
  }

  std::size_t max_pending_;
  std::function<void(const Stamp&, const Set&)> on_drop_;
  std::map<Stamp, Set> pending_;
};

}  // namespace objrec::service
