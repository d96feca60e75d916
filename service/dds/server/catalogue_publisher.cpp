#include "catalogue_publisher.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/topics.hpp"

namespace objrec::service {

CataloguePublisher::CataloguePublisher(const dds::Participant& participant) {
  topic_ = dds::Topic<dds::CatalogueMsg>(participant, dds::topics::kCatalogue);
  dds::Qos q;
  dds::topics::catalogueQos(q);
  writer_ = dds::Writer<dds::CatalogueMsg>(participant, topic_, q);
}

void CataloguePublisher::publish(ModelStore& store) {
  const auto objects = store.catalogue();
  const std::uint64_t version = store.library()->catalogueVersion();
  std::map<std::string, std::string> now;
  for (const auto& o : objects) {
    std::string sig;
    for (const auto& v : o.views) sig += std::to_string(v.id) + ":" + v.name + ":" + std::to_string(v.points) + ";";
    now[o.info.name] = sig;
    if (auto it = published_.find(o.info.name); it != published_.end() && it->second == sig) continue;
    dds::Arena arena;
    dds::CatalogueMsg m{};
    m.object = arena.str(o.info.name);
    m.catalogue_version = version;
    m.total_points = o.info.total_points;
    m.created_at = arena.str(o.info.created_at);
    auto* views = arena.array<dds::CatalogueViewMsg>(o.views.size());
    for (std::size_t i = 0; i < o.views.size(); ++i) {
      views[i].id = o.views[i].id;
      views[i].name = arena.str(o.views[i].name);
      views[i].points = o.views[i].points;
      views[i].frames = o.views[i].frames;
      views[i].added_at = arena.str(o.views[i].added_at);
    }
    dds::setSequence(m.views, views, o.views.size());
    writer_.write(m);
  }
  for (const auto& [name, sig] : published_) {
    if (now.count(name)) continue;
    dds::Arena arena;
    dds::CatalogueMsg m{};
    m.object = arena.str(name);
    writer_.dispose(m);  // the object was removed: its instance goes NOT_ALIVE_DISPOSED
  }
  published_ = std::move(now);
}

void CataloguePublisher::close() {
  writer_ = {};
  topic_ = {};
}

}  // namespace objrec::service
