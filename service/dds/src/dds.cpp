#include "objrec/dds/dds.hpp"

#include "objrec/dds/settings.hpp"

#include <spdlog/spdlog.h>

namespace objrec::dds {

namespace {
std::string message(const std::string& api, dds_return_t rc, const std::string& what) {
  std::string m = api;
  if (!what.empty()) m += "(" + what + ")";
  return m + ": " + dds_strretcode(rc);
}
}  // namespace

DdsError::DdsError(const std::string& api, dds_return_t rc, const std::string& what)
    : objrec::Error(ErrorCode::Io, message(api, rc, what)), rc_(rc) {}

dds_return_t check(dds_return_t rc, const char* api, const std::string& what) {
  if (rc < 0) throw DdsError(api, rc, what);
  return rc;
}

dds_duration_t toDuration(std::chrono::nanoseconds d) {
  if (d.count() < 0) return 0;
  if (d >= std::chrono::hours(24 * 365)) return DDS_INFINITY;
  return dds_duration_t(d.count());
}

// ---- Entity ------------------------------------------------------------------------------------------------

void Entity::reset() {
  if (handle_ <= 0) return;
  const dds_return_t rc = dds_delete(handle_);
  // ALREADY_DELETED / BAD_PARAMETER: its parent (the participant) was deleted first, which deleted it too.
  if (rc < 0 && rc != DDS_RETCODE_ALREADY_DELETED && rc != DDS_RETCODE_BAD_PARAMETER)
    spdlog::warn("dds_delete({}): {}", what_.empty() ? std::to_string(handle_) : what_, dds_strretcode(rc));
  handle_ = 0;
}

void Entity::setStatusMask(std::uint32_t mask) const {
  check(dds_set_status_mask(handle_, mask), "dds_set_status_mask", what_);
}

std::uint32_t Entity::takeStatus(std::uint32_t mask) const {
  std::uint32_t status = 0;
  check(dds_take_status(handle_, &status, mask), "dds_take_status", what_);
  return status;
}

// ---- Qos ---------------------------------------------------------------------------------------------------

Qos::Qos() : qos_(dds_create_qos()) {
  if (!qos_) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES, "");
}
Qos::~Qos() { dds_delete_qos(qos_); }

Qos& Qos::reliable(std::chrono::milliseconds max_blocking) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, toDuration(max_blocking));
  return *this;
}
Qos& Qos::bestEffort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::volatileDurability() {
  dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::transientLocal() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::keepLast(std::int32_t depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::keepAll() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::resourceLimits(std::int32_t max_samples, std::int32_t max_instances, std::int32_t max_samples_per_instance) {
  dds_qset_resource_limits(qos_, max_samples, max_instances, max_samples_per_instance);
  return *this;
}
Qos& Qos::autodispose(bool on) {
  dds_qset_writer_data_lifecycle(qos_, on);
  return *this;
}
Qos& Qos::partition(const std::string& name) {
  dds_qset_partition1(qos_, name.c_str());
  return *this;
}

Qos& Qos::xcdr1Only() {
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos_, 1, &xcdr1);
  return *this;
}

Entity makeSubscriber(const Participant& p, const std::string& partition) {
  Qos q;
  q.partition(partition);
  return Entity(check(dds_create_subscriber(p.get(), q.get(), nullptr), "dds_create_subscriber", partition),
                "subscriber in partition " + partition);
}

Entity makePublisher(const Participant& p, const std::string& partition) {
  Qos q;
  q.partition(partition);
  return Entity(check(dds_create_publisher(p.get(), q.get(), nullptr), "dds_create_publisher", partition),
                "publisher in partition " + partition);
}

// ---- Participant, conditions, waitset ----------------------------------------------------------------------

Participant::Participant(std::shared_ptr<Domain> domain) : domain_(std::move(domain)) {
  const std::string what = "domain " + std::to_string(domain_->id());
  entity_ = Entity(check(dds_create_participant(dds_domainid_t(domain_->id()), nullptr, nullptr),
                         "dds_create_participant", what),
                   "participant on " + what);
}

int Participant::domainId() const { return domain_->id(); }

GuardCondition::GuardCondition(const Participant& p)
    : entity_(check(dds_create_guardcondition(p.get()), "dds_create_guardcondition"), "guard condition") {}

void GuardCondition::set() const { check(dds_set_guardcondition(entity_.get(), true), "dds_set_guardcondition"); }

bool GuardCondition::take() const {
  bool triggered = false;
  check(dds_take_guardcondition(entity_.get(), &triggered), "dds_take_guardcondition");
  return triggered;
}

ReadCondition::ReadCondition(dds_entity_t reader, const std::string& what)
    : entity_(check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition", what),
              "read condition " + what) {}

WaitSet::WaitSet(const Participant& p)
    : entity_(check(dds_create_waitset(p.get()), "dds_create_waitset"), "waitset") {}

void WaitSet::attach(dds_entity_t entity, dds_attach_t tag, const std::string& what) {
  check(dds_waitset_attach(entity_.get(), entity, tag), "dds_waitset_attach", what);
}

void WaitSet::detach(dds_entity_t entity, const std::string& what) {
  check(dds_waitset_detach(entity_.get(), entity), "dds_waitset_detach", what);
}

std::vector<dds_attach_t> WaitSet::wait(std::chrono::milliseconds timeout) const {
  dds_attach_t tags[16];
  const dds_return_t n = check(dds_waitset_wait(entity_.get(), tags, 16, toDuration(timeout)), "dds_waitset_wait");
  return std::vector<dds_attach_t>(tags, tags + std::min<dds_return_t>(n, 16));
}

}  // namespace objrec::dds
