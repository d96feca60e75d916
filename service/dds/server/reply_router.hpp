// Reply routing: one reply writer per client id and reply kind, on the client's own topic
// (objrec/result/<client_id>, objrec/enrolment/reply/<client_id>; see objrec/dds/topics.hpp for why).
//
// Writers are created when the service discovers a client's reply reader (built-in DCPSSubscription topic, so
// that the client can tell the service is ready for it before it sends anything), or at the latest when the
// client's first request needs its reply. They are deleted by sweep() once no reader has matched them for a
// while (the client is gone), and there are at most `max_clients` of each kind.
#pragma once

#include "objrec/dds/dds.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace objrec::service {

template <class T>
class ReplyWriters {
 public:
  ReplyWriters(const dds::Participant& participant, std::string prefix, std::size_t max_clients)
      : participant_(participant), prefix_(std::move(prefix)), max_clients_(max_clients) {}

  /// Creates the writer for `client_id` if it does not exist. Returns false (and logs) when the id is not
  /// usable in a topic name or the client limit is reached.
  bool ensure(const std::string& client_id) { return bool(get(client_id)); }

  /// Writes `reply` to `client_id`'s topic. False when the client's writer cannot exist (see ensure()).
  /// Throws DdsError when the write fails.
  bool send(const std::string& client_id, const T& reply) {
    auto entry = get(client_id);
    if (!entry) return false;
    entry->writer.write(reply);
    entry->last_used_ns.store(nowNs());
    return true;
  }

  /// True when `client_id`'s writer exists and a reader of its topic is matched (the client listens). Creates nothing.
  bool listening(const std::string& client_id) const {
    std::shared_ptr<Entry> e;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = clients_.find(client_id);
      if (it == clients_.end()) return false;
      e = it->second;
    }
    return e->writer.matched().current > 0;
  }

  /// Deletes the writers that had no matched reader for at least `idle`.
  void sweep(std::chrono::seconds idle) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = nowNs();
    for (auto it = clients_.begin(); it != clients_.end();) {
      Entry& e = *it->second;
      if (e.writer.matched().current > 0) e.last_used_ns.store(now);
      if (now - e.last_used_ns.load() > std::chrono::duration_cast<std::chrono::nanoseconds>(idle).count())
        it = clients_.erase(it);  // the entry (and its entities) goes when the last in-flight send lets go of it
      else
        ++it;
    }
  }

  /// Waits until every reply written so far is acknowledged (or `timeout` passes), e.g. before shutdown.
  void waitForAcks(std::chrono::milliseconds timeout) {
    std::map<std::string, std::shared_ptr<Entry>> copy;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      copy = clients_;
    }
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (auto& [id, e] : copy) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (e->writer.matched().current > 0) e->writer.waitForAcks(std::max(left, std::chrono::milliseconds(0)));
    }
  }

  /// Deletes every writer (and its topic) now.
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    clients_.clear();
  }

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return clients_.size();
  }

 private:
  struct Entry {
    dds::Topic<T> topic;
    dds::Writer<T> writer;
    std::atomic<std::int64_t> last_used_ns{0};
  };

  static std::int64_t nowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  std::shared_ptr<Entry> get(const std::string& client_id);

  const dds::Participant& participant_;
  const std::string prefix_;
  const std::size_t max_clients_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Entry>> clients_;
};

}  // namespace objrec::service

#include "reply_router_impl.hpp"
