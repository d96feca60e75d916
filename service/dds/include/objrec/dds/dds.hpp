// A small RAII layer over the Cyclone DDS 0.10 C API (the C++ binding is not packaged in Debian 12).
//
// Every dds_* call whose return code can fail goes through check(): a negative code throws DdsError whose
// message names the API, what it was called on, and dds_strretcode() -- "dds_create_topic(objrec/request):
// Bad parameter". Destructors never throw: a failing dds_delete is logged.
//
// Lifecycle (what every program here does, in this order):
//   Domain::acquire (config XML)  ->  Participant  ->  Topic<T>  ->  Reader<T> / Writer<T>
//   ->  WaitSet (+ ReadCondition, GuardCondition, status conditions)  ->  wait loop
//   ->  ~Participant: dds_delete(participant) deletes every entity created under it  ->  ~Domain.
// Entity wrappers are declared in that order in their owners, so that C++ destroys them in reverse (children
// first). An owner that deletes its participant explicitly resets the children first, so that no wrapper is left
// holding the handle of an entity that no longer exists.
//
// Threading: Cyclone entities may be used from any thread; Writer::write and Reader::take are thread-safe.
#pragma once

#include "objrec/dds/xcdr1_guard.hpp"
#include "objrec/error.hpp"

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace objrec::dds {

/// A failed Cyclone call. ErrorCode::Io: the middleware is objrec's network i/o (exit code 5 in the CLIs).
class DdsError : public objrec::Error {
 public:
  DdsError(const std::string& api, dds_return_t rc, const std::string& what);
  dds_return_t retcode() const { return rc_; }

 private:
  dds_return_t rc_;
};

/// Throws DdsError when `rc` < 0 (Cyclone's error convention for return codes and entity handles alike).
dds_return_t check(dds_return_t rc, const char* api, const std::string& what = "");

dds_duration_t toDuration(std::chrono::nanoseconds d);

/// Owns one entity handle; dds_delete on destruction. Move-only.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle, std::string what = "") : handle_(handle), what_(std::move(what)) {}
  ~Entity() { reset(); }
  Entity(Entity&& o) noexcept : handle_(std::exchange(o.handle_, 0)), what_(std::move(o.what_)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      handle_ = std::exchange(o.handle_, 0);
      what_ = std::move(o.what_);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  const std::string& what() const { return what_; }
  /// Deletes the entity now (and every entity created under it).
  void reset();

  /// Status bits to track (DDS_*_STATUS), e.g. before attaching the entity to a waitset.
  void setStatusMask(std::uint32_t mask) const;
  /// Reads and clears the status bits in `mask` that changed since the last call.
  std::uint32_t takeStatus(std::uint32_t mask) const;

 private:
  dds_entity_t handle_ = 0;
  std::string what_;
};

/// QoS builder. Every profile the programs use is spelled out in topics.hpp with these calls.
class Qos {
 public:
  Qos();
  ~Qos();
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;

  Qos& reliable(std::chrono::milliseconds max_blocking = std::chrono::milliseconds(1000));
  Qos& bestEffort();
  Qos& volatileDurability();
  Qos& transientLocal();
  Qos& keepLast(std::int32_t depth);
  Qos& keepAll();
  /// DDS_LENGTH_UNLIMITED (-1) for any of them means no limit.
  Qos& resourceLimits(std::int32_t max_samples, std::int32_t max_instances, std::int32_t max_samples_per_instance);
  /// Whether unregistering an instance (or deleting the writer) also disposes it.
  Qos& autodispose(bool on);
  /// Publishers and subscribers only (Cyclone takes the partition from them, not from readers / writers).
  Qos& partition(const std::string& name);
  /// Data representation XCDR1 (plain CDR) only, as ROS 2 and objrec write: a reader then matches no writer that
  /// announces XCDR2. Bytes are checked by the topic (TopicEncoding::Xcdr1Only), not by this.
  Qos& xcdr1Only();
  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// The generated C type and its topic descriptor; specialised in types.hpp for every IDL type used.
template <class T>
struct TypeSupport;

/// One sample of a generated C type, owning its nested buffers (dds_sample_free(DDS_FREE_ALL) on destruction).
/// Filled by Reader::take; or filled by hand with dds_alloc'ed / dds_string_dup'ed members.
template <class T>
class Sample {
 public:
  Sample() : p_(static_cast<T*>(dds_alloc(sizeof(T)))) {}
  ~Sample() {
    if (p_) dds_sample_free(p_, TypeSupport<T>::descriptor(), DDS_FREE_ALL);
  }
  Sample(Sample&& o) noexcept : p_(std::exchange(o.p_, nullptr)) {}
  Sample& operator=(Sample&& o) noexcept {
    if (this != &o) {
      this->~Sample();
      p_ = std::exchange(o.p_, nullptr);
    }
    return *this;
  }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  T* get() { return p_; }
  const T* get() const { return p_; }
  T* operator->() { return p_; }
  const T* operator->() const { return p_; }
  T& operator*() { return *p_; }
  const T& operator*() const { return *p_; }

 private:
  T* p_;
};

class Domain;

/// A domain participant (and, through it, the domain's configuration).
class Participant {
 public:
  Participant() = default;  ///< no participant yet (assign one later)
  /// Joins `domain`, which must have been acquired with its configuration (settings.hpp).
  explicit Participant(std::shared_ptr<Domain> domain);
  dds_entity_t get() const { return entity_.get(); }
  int domainId() const;
  /// Deletes the participant and every entity under it (readers, writers, topics, waitsets, conditions).
  void reset() { entity_.reset(); }

 private:
  std::shared_ptr<Domain> domain_;  // outlives the participant entity (declared first, destroyed last)
  Entity entity_;
};

/// Which received samples a topic lets Cyclone deserialise: any encoding, or plain CDR only (xcdr1_guard.hpp;
/// for topics this process reads from others).
enum class TopicEncoding { Any, Xcdr1Only };

template <class T>
class Topic {
 public:
  Topic() = default;
  Topic(const Participant& p, const std::string& name, TopicEncoding encoding = TopicEncoding::Any)
      : name_(name),
        entity_(encoding == TopicEncoding::Xcdr1Only
                    ? createXcdr1OnlyTopic(p.get(), TypeSupport<T>::descriptor(), name)
                    : check(dds_create_topic(p.get(), TypeSupport<T>::descriptor(), name.c_str(), nullptr, nullptr),
                            "dds_create_topic", name),
                name) {}
  dds_entity_t get() const { return entity_.get(); }
  const std::string& name() const { return name_; }
  explicit operator bool() const { return bool(entity_); }

 private:
  std::string name_;
  Entity entity_;
};

/// Publication / subscription matched counts.
struct MatchedCounts {
  std::uint32_t current = 0;  ///< remote endpoints matched now
  std::uint32_t total = 0;    ///< ever matched
};

template <class T>
class Writer {
 public:
  Writer() = default;
  Writer(const Participant& p, const Topic<T>& topic, const Qos& qos) : Writer(p.get(), topic, qos) {}
  /// Under `parent`: a participant, or a publisher (makePublisher) for a partition.
  Writer(dds_entity_t parent, const Topic<T>& topic, const Qos& qos)
      : topic_name_(topic.name()),
        entity_(check(dds_create_writer(parent, topic.get(), qos.get(), nullptr), "dds_create_writer", topic.name()),
                topic.name()) {}

  void write(const T& sample) const { check(dds_write(entity_.get(), &sample), "dds_write", topic_name_); }
  /// Disposes the instance named by the key fields of `sample` (keyed topics only).
  void dispose(const T& sample) const { check(dds_dispose(entity_.get(), &sample), "dds_dispose", topic_name_); }
  MatchedCounts matched() const {
    dds_publication_matched_status_t s;
    check(dds_get_publication_matched_status(entity_.get(), &s), "dds_get_publication_matched_status", topic_name_);
    return {s.current_count, s.total_count};
  }
  /// Waits until every matched reliable reader acknowledged what was written. False on timeout.
  bool waitForAcks(std::chrono::milliseconds timeout) const {
    const dds_return_t rc = dds_wait_for_acks(entity_.get(), toDuration(timeout));
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    check(rc, "dds_wait_for_acks", topic_name_);
    return true;
  }
  dds_entity_t get() const { return entity_.get(); }
  const Entity& entity() const { return entity_; }
  const std::string& topicName() const { return topic_name_; }
  explicit operator bool() const { return bool(entity_); }

 private:
  std::string topic_name_;
  Entity entity_;
};

template <class T>
class Reader {
 public:
  Reader() = default;
  Reader(const Participant& p, const Topic<T>& topic, const Qos& qos) : Reader(p.get(), topic, qos) {}
  /// Under `parent`: a participant, or a subscriber (makeSubscriber) for a partition.
  Reader(dds_entity_t parent, const Topic<T>& topic, const Qos& qos)
      : topic_name_(topic.name()),
        entity_(check(dds_create_reader(parent, topic.get(), qos.get(), nullptr), "dds_create_reader", topic.name()),
                topic.name()) {}

  /// Takes the next sample into `out` (replacing its content). Returns false when there is none.
  /// `info` receives the sample info; samples without data (dispose / unregister notices) are returned too,
  /// with info.valid_data false.
  bool take(Sample<T>& out, dds_sample_info_t& info) const {
    // Free what `out` held, then let Cyclone deserialise into a fresh zeroed struct it may allocate into.
    out = Sample<T>();
    void* buf[1] = {out.get()};
    const dds_return_t n = check(dds_take(entity_.get(), buf, &info, 1, 1), "dds_take", topic_name_);
    return n > 0;
  }
  /// Takes the next sample that carries data, skipping notices. Returns false when there is none.
  bool takeValid(Sample<T>& out, dds_sample_info_t* info_out = nullptr) const {
    dds_sample_info_t info;
    while (take(out, info)) {
      if (info.valid_data) {
        if (info_out) *info_out = info;
        return true;
      }
    }
    return false;
  }
  MatchedCounts matched() const {
    dds_subscription_matched_status_t s;
    check(dds_get_subscription_matched_status(entity_.get(), &s), "dds_get_subscription_matched_status", topic_name_);
    return {s.current_count, s.total_count};
  }
  dds_entity_t get() const { return entity_.get(); }
  const Entity& entity() const { return entity_; }
  const std::string& topicName() const { return topic_name_; }
  explicit operator bool() const { return bool(entity_); }

 private:
  std::string topic_name_;
  Entity entity_;
};

/// A subscriber / publisher whose readers / writers match only endpoints of a common partition (one name, no
/// wildcards intended): the readers and writers created under it are in `partition`.
Entity makeSubscriber(const Participant& p, const std::string& partition);
Entity makePublisher(const Participant& p, const std::string& partition);

/// A guard condition: set() from any thread (a signal handler's helper thread, a destructor) wakes a waitset.
class GuardCondition {
 public:
  GuardCondition() = default;
  explicit GuardCondition(const Participant& p);
  void set() const;
  /// Reads and resets the trigger.
  bool take() const;
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

/// A read condition on a reader: triggers while the reader holds samples in any state.
class ReadCondition {
 public:
  ReadCondition() = default;
  ReadCondition(dds_entity_t reader, const std::string& what);
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

/// A waitset; entities are attached with a caller-chosen tag that wait() returns for each triggered one.
class WaitSet {
 public:
  WaitSet() = default;
  explicit WaitSet(const Participant& p);
  void attach(dds_entity_t entity, dds_attach_t tag, const std::string& what);
  void detach(dds_entity_t entity, const std::string& what);
  /// Blocks until something attached triggers or `timeout` passes; returns the tags of what triggered
  /// (empty on timeout).
  std::vector<dds_attach_t> wait(std::chrono::milliseconds timeout) const;
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

}  // namespace objrec::dds
