#include "objrec/remote_catalogue.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <string>

namespace objrec {

namespace {

// A refused change becomes the error (and exit code) of its status.
void checkReply(const EnrolmentReply& r) {
  if (!r.ok()) throw Error(errorCodeOf(r.status), std::string(toString(r.status)) + ": " + r.message);
}

}  // namespace

RemoteCatalogue::RemoteCatalogue(Client& client, std::chrono::milliseconds timeout, std::chrono::milliseconds catalogue_wait)
    : client_(client), timeout_(timeout), catalogue_wait_(catalogue_wait) {}

AddedView RemoteCatalogue::addView(const AddViewAct& act) {
  AddViewOptions options;
  options.viewpoint = act.viewpoint;
  options.replace = act.replace;
  options.register_view = act.register_view;
  options.source = act.source;
  const EnrolmentReply r = client_.addView(act.object, act.view, act.frames, options, timeout_);
  checkReply(r);
  AddedView out;
  out.object = act.object;
  out.view = act.view;
  out.view_id = r.view_id;
  out.points = r.points;
  out.frames = act.frames.size();
  out.replaced = r.replaced;
  out.registered = r.registered;
  if (r.registered) {
    out.fitness = r.registration_fitness;
    out.coverage = r.registration_coverage;
    out.T_object_input = r.T_object_input;
  }
  out.catalogue_version = r.catalogue_version;
  return out;
}

ImportedDataset RemoteCatalogue::importDataset(const std::string& dir, const ImportOptions& options, const ImportProgressFn&) {
  ImportDatasetOptions o;
  o.replace = options.replace;
  o.stop_on_error = options.stop_on_error;
  o.jobs = options.jobs;
  const EnrolmentReply r = client_.importDataset(dir, o, timeout_);
  // A partly failed import still reports what it did; one refused as a whole (no file looked at) is an error.
  if (r.status != ReplyStatus::Ok && r.files == 0) checkReply(r);
  ImportedDataset out;
  out.files = r.files;
  out.imported = r.imported;
  out.skipped = r.skipped;
  out.failed = r.failed;
  out.error_messages = r.errors;
  if (!r.ok()) {
    out.failure = errorCodeOf(r.status);
    out.failure_message = std::string(toString(r.status)) + ": " + r.message;
  }
  out.seconds = r.seconds;
  out.catalogue_version = r.catalogue_version;
  return out;
}

CatalogueList RemoteCatalogue::list() {
  CatalogueList out;
  for (const auto& e : client_.catalogue(catalogue_wait_)) {
    ObjectSummary s;
    s.name = e.object;
    s.views = e.views.size();
    s.points = e.total_points;
    s.created_at = e.created_at;
    s.shape_known = !e.views.empty();  // an object with views is no primitive; a primitive's shape is not published
    out.catalogue_version = std::max(out.catalogue_version, e.catalogue_version);
    out.objects.push_back(std::move(s));
  }
  // An object's sample carries the version that last changed it; a removal disposes the object and so shows only
  // in the service's status (published once a second).
  if (const auto status = client_.status(std::min(catalogue_wait_, std::chrono::milliseconds(1500))))
    out.catalogue_version = std::max(out.catalogue_version, status->catalogue_version);
  return out;
}

ShownObject RemoteCatalogue::show(const std::string& object, const std::string& view) {
  const auto catalogue = client_.catalogue(catalogue_wait_);
  const CatalogueEntry* entry = nullptr;
  std::string known;
  for (const auto& e : catalogue) {
    if (e.object == object) entry = &e;
    known += (known.empty() ? "" : ", ") + e.object;
  }
  if (!entry)
    throw Error(ErrorCode::NotFound, "the service has no object '" + object + "'; its objects: " + (known.empty() ? "(none)" : known));
  ShownObject out;
  out.object = entry->object;
  std::string views;
  for (const auto& v : entry->views) {
    views += (views.empty() ? "" : ", ") + v.name;
    if (!view.empty() && v.name != view) continue;
    ShownView s;
    s.id = v.id;
    s.object = entry->object;
    s.view = v.name;
    s.points = v.points;
    s.frames = v.frames;
    s.added_at = v.added_at;
    out.views.push_back(std::move(s));
  }
  if (!view.empty() && out.views.empty())
    throw Error(ErrorCode::NotFound, "object '" + object + "' has no view '" + view + "' in the service; its views: " +
                                         (views.empty() ? "(none)" : views));
  return out;
}

Removal RemoteCatalogue::remove(const std::string& object, const std::string& view) {
  const EnrolmentReply r = view.empty() ? client_.removeObject(object, timeout_) : client_.removeView(object, view, timeout_);
  checkReply(r);
  Removal out;
  out.object = object;
  out.view = view;
  if (!view.empty()) out.removed_views = 1;  // the reply does not count an object's views
  out.catalogue_version = r.catalogue_version;
  return out;
}

AddedPrimitive RemoteCatalogue::addPrimitive(const std::string&, const Primitive&, bool) {
  throw Error(ErrorCode::InvalidInput, "add-primitive works on a database file only (--db FILE); a service on "
                                       "that file publishes the primitive when it next polls the file");
}

}  // namespace objrec
