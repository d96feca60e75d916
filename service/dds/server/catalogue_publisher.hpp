// objrec/catalogue: one Catalogue_ sample per object (keyed by the object's name, TRANSIENT_LOCAL, so that a late
// client reads the whole catalogue), with its views and the catalogue version. An object is written again only
// when its views changed, and disposed when it is removed (its instance goes NOT_ALIVE_DISPOSED).
//
// One thread at a time: start-up, then the enrolment thread.
#pragma once

#include "model_store.hpp"

#include "objrec/dds/dds.hpp"
#include "objrec/dds/types.hpp"

#include <map>
#include <string>

namespace objrec::service {

class CataloguePublisher {
 public:
  CataloguePublisher() = default;
  /// Creates the topic and its writer. Throws dds::DdsError.
  explicit CataloguePublisher(const dds::Participant& participant);

  /// Publishes what changed in `store`'s catalogue since the last call (everything the first time).
  void publish(ModelStore& store);
  /// Deletes the writer and the topic.
  void close();

 private:
  dds::Topic<dds::CatalogueMsg> topic_;
  dds::Writer<dds::CatalogueMsg> writer_;
  std::map<std::string, std::string> published_;  // object -> signature of what was published
};

}  // namespace objrec::service
