#include "objrec/dds/topics.hpp"

namespace objrec::dds::topics {

bool validClientId(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
      return false;
  return true;
}

void requestWriterQos(Qos& q) {
  // A writer blocks (up to 10 s) while the service's reader is full, instead of dropping a request.
  q.reliable(std::chrono::seconds(10)).volatileDurability().keepAll();
}

void requestReaderQos(Qos& q) {
  // 64 samples at most are held by the middleware; the service takes them into its own bounded queue at once.
  // XCDR1 only, as objrec's clients write (xcdr1_guard.hpp).
  q.reliable().volatileDurability().keepAll().resourceLimits(64, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED).xcdr1Only();
}

void replyWriterQos(Qos& q) { q.reliable(std::chrono::seconds(5)).transientLocal().keepLast(32); }
// A client takes its replies as they arrive; the limit bounds what a misbehaving writer can pile up (a full
// reader stops acknowledging, and the reliable writer waits or drops after its blocking time).
void replyReaderQos(Qos& q) {
  q.reliable().transientLocal().keepAll().resourceLimits(kMaxPendingReplies, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
}

// KEEP_LAST bounds the samples per instance; the instance limit bounds the keys (objects).
void catalogueQos(Qos& q) {
  q.reliable().transientLocal().keepLast(1).autodispose(false).resourceLimits(kMaxCatalogueObjects, kMaxCatalogueObjects, 1);
}
void statusQos(Qos& q) { q.reliable().transientLocal().keepLast(1).resourceLimits(1, 1, 1); }  // keyless
void memberQos(Qos& q) { q.reliable().transientLocal().keepLast(1).resourceLimits(1024, 1024, 1); }
// The ROS 2 types are keyless: one instance, ten samples.
void rosDefaultQos(Qos& q) { q.reliable().volatileDurability().keepLast(10).resourceLimits(10, 1, 10); }

}  // namespace objrec::dds::topics
