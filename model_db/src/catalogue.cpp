#include "objrec/catalogue.hpp"

#include "objrec/error.hpp"

namespace objrec {

namespace {

ShownView shownView(const ViewInfo& v) {
  ShownView s;
  s.id = v.id;
  s.object = v.object;
  s.view = v.name;
  s.points = v.points;
  s.frames = v.frames;
  s.added_at = v.added_at;
  s.has_normals = v.has_normals;
  s.voxel_size = v.voxel_size;
  s.viewpoint = v.viewpoint;
  s.source = v.source;
  s.descriptors = v.descriptors;
  return s;
}

}  // namespace

LocalCatalogue::LocalCatalogue(ModelDatabase& db, Config config) : db_(db), config_(std::move(config)) {}

AddedView LocalCatalogue::addView(const AddViewAct& act) {
  Config config = config_;
  if (act.register_view) config.enrolment.register_to_object = true;
  Enroller enroller(db_, config);
  const AddViewResult r = enroller.addView(act.object, act.view, act.frames, act.source, act.viewpoint,
                                           act.replace ? IfViewExists::Replace : IfViewExists::Fail);
  AddedView out;
  out.object = act.object;
  out.view = act.view;
  out.view_id = r.view_id;
  out.points = r.points;
  out.frames = act.frames.size();
  out.replaced = r.replaced;
  out.registered = r.registration.performed;
  if (out.registered) {
    out.fitness = r.registration.fitness;
    out.coverage = r.registration.coverage;
    out.T_object_input = r.registration.T_object_input;
    out.reference_views = r.registration.reference_views;
  }
  out.catalogue_version = db_.catalogueVersion();
  return out;
}

ImportedDataset LocalCatalogue::importDataset(const std::string& dir, const ImportOptions& options,
                                              const ImportProgressFn& progress) {
  Enroller enroller(db_, config_);
  const ImportReport report = enroller.importDataset(dir, options, progress);
  ImportedDataset out;
  out.files = report.files;
  out.imported = report.imported;
  out.skipped = report.skipped;
  out.failed = report.errors.size();
  out.replaced = report.replaced;
  out.stopped = report.stopped;
  for (const auto& e : report.errors) out.error_messages.push_back(e.message);
  out.issues = report.errors;
  if (!report.errors.empty()) {
    out.failure = report.errors.front().code;
    out.failure_message = std::to_string(report.errors.size()) + " file(s) failed; first: " + report.errors.front().message;
  }
  out.seconds = report.seconds;
  out.catalogue_version = db_.catalogueVersion();
  return out;
}

CatalogueList LocalCatalogue::list() {
  CatalogueList out;
  for (const auto& o : db_.listObjects())
    out.objects.push_back({o.name, o.view_count, o.total_points, o.created_at, true, o.primitive});
  out.catalogue_version = db_.catalogueVersion();
  return out;
}

ShownObject LocalCatalogue::show(const std::string& object, const std::string& view) {
  ShownObject out;
  out.object = object;
  out.primitive = db_.getPrimitive(object);  // NotFound names the known objects
  if (out.primitive) {
    if (!view.empty())
      throw Error(ErrorCode::NotFound, "object '" + object + "' is a primitive (" + describe(*out.primitive) +
                                           ") and has no views, so no view '" + view + "'");
    return out;
  }
  for (const auto& v : db_.listViews(object))
    if (view.empty() || v.name == view) out.views.push_back(shownView(v));
  if (!view.empty() && out.views.empty()) db_.getView(object, view);  // throws NotFound naming the views there are
  return out;
}

Removal LocalCatalogue::remove(const std::string& object, const std::string& view) {
  Removal out;
  out.object = object;
  out.view = view;
  if (view.empty()) {
    const auto primitive = db_.getPrimitive(object);  // NotFound names the known objects
    out.removed_views = primitive ? 0 : db_.listViews(object).size();
    out.primitive = primitive;
    db_.removeObject(object);
  } else {
    db_.removeView(object, view);
    out.removed_views = 1;
  }
  out.catalogue_version = db_.catalogueVersion();
  return out;
}

AddedPrimitive LocalCatalogue::addPrimitive(const std::string& object, const Primitive& primitive, bool replace) {
  AddedPrimitive out;
  out.object = object;
  out.primitive = primitive;
  if (replace)
    for (const auto& info : db_.listObjects()) out.replaced = out.replaced || (info.name == object && info.primitive);
  out.object_id = db_.addPrimitive(object, primitive, replace);
  out.catalogue_version = db_.catalogueVersion();
  return out;
}

}  // namespace objrec
