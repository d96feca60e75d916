// Where recognition requests come in (issue 15 section 1): objrec/request in this instance's own partition
// (fleet::instancePartition, what fleet-aware clients address), and objrec/request in the default partition
// (what today's clients write) while this instance holds the unaddressed path. A request seen before -- the same
// client and request id, by either path or resent by its client -- is taken once.
//
// Dispatcher thread only.
#pragma once

#include "objrec/dds/dds.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/dds/types.hpp"

#include <cstdint>
#include <string>

namespace objrec::service {

class RequestIntake {
 public:
  RequestIntake() = default;
  /// Creates the addressed reader (in `partition`) and attaches its read condition to `waitset` with `tag`.
  RequestIntake(const dds::Participant& participant, const dds::Topic<dds::RecognitionRequestMsg>& topic,
                const std::string& partition, std::size_t dedup_window, dds::WaitSet& waitset, dds_attach_t tag);

  /// Creates (on) or deletes (off) the reader of the unaddressed path. Requests it held but not taken yet are
  /// lost with it; the client times out and resends.
  void serveDefaultPath(bool on);
  bool servesDefaultPath() const { return bool(default_reader_); }

  /// Takes the next request not seen before; repeats are logged, counted and dropped (they are answered by the
  /// first copy). False when no request is left.
  bool take(dds::Sample<dds::RecognitionRequestMsg>& out);
  std::uint64_t duplicates() const { return duplicates_; }
  /// Shutdown, step 1: the readers' conditions go (nothing more is dispatched); take() still drains the readers.
  void detach();
  /// Shutdown, step 2: the readers go, so that clients see the instance leave.
  void close();

 private:
  void attach(const dds::Reader<dds::RecognitionRequestMsg>& reader, dds::ReadCondition& condition);

  const dds::Participant* participant_ = nullptr;
  const dds::Topic<dds::RecognitionRequestMsg>* topic_ = nullptr;
  dds::WaitSet* waitset_ = nullptr;
  dds_attach_t tag_ = 0;
  dds::Entity subscriber_;  // in this instance's partition
  dds::Reader<dds::RecognitionRequestMsg> addressed_reader_, default_reader_;
  dds::ReadCondition addressed_condition_, default_condition_;
  dds::fleet::SeenRequests seen_{1};
  std::uint64_t duplicates_ = 0;
};

}  // namespace objrec::service
