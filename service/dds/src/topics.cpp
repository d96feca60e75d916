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
  q.reliable().volatileDurability().keepAll().resourceLimits(64, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
}

void replyWriterQos(Qos& q) { q.reliable(std::chrono::seconds(5)).transientLocal().keepLast(32); }
void replyReaderQos(Qos& q) { q.reliable().transientLocal().keepAll(); }

void catalogueQos(Qos& q) { q.reliable().transientLocal().keepLast(1).autodispose(false); }
void statusQos(Qos& q) { q.reliable().transientLocal().keepLast(1); }
void rosDefaultQos(Qos& q) { q.reliable().volatileDurability().keepLast(10); }

}  // namespace objrec::dds::topics
