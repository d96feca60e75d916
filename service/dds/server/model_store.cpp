#include "model_store.hpp"

#include "objrec/catalogue.hpp"
#include "objrec/error.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

namespace objrec::service {

namespace {

ModelDatabase openReadOnly(const std::string& path, bool create) {
  if (create) {
    // Creates the file (and its schema) when missing; a file that exists is only checked.
    ModelDatabase::open(path, OpenMode::ReadWrite, true);
  }
  return ModelDatabase::open(path, OpenMode::ReadOnly);
}

}  // namespace

ModelStore::ModelStore(std::string path, Config config, bool create_if_missing)
    : path_(std::move(path)), config_(std::move(config)), ro_(openReadOnly(path_, create_if_missing)) {}

ModelStore::~ModelStore() = default;  // closes both connections (ModelDatabase never throws on close)

void ModelStore::load() { rebuild(); }

std::shared_ptr<const ModelLibrary> ModelStore::library() const {
  std::lock_guard<std::mutex> lock(library_mutex_);
  return library_;
}

void ModelStore::rebuild() {
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t version = 0;
  std::vector<NamedPrimitive> primitives;
  std::vector<ModelViewData> views = ro_.loadAllViews(&version, &primitives);  // one consistent snapshot, labelled
  const std::size_t n_views = views.size();
  auto next = ModelLibrary::build(std::move(views), config_.recognition, version, library(), std::move(primitives));
  if (next->missingDescriptors() > 0)
    spdlog::warn("event=missing_descriptors views={} db={}: described at load; run `objrec-enroll --db {} reindex`",
                 next->missingDescriptors(), path_, path_);
  {
    std::lock_guard<std::mutex> lock(library_mutex_);
    library_ = next;
  }
  spdlog::info("event=library_built catalogue_version={} objects={} views={} ms={:.0f}", version, next->objects().size(),
               n_views, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
}

EnrolmentOutcome ModelStore::apply(const EnrolmentChange& c) {
  if (!rw_) {
    // Database error when read-only; another process's lock is waited for up to db_busy_timeout_ms, then Busy.
    rw_.emplace(ModelDatabase::open(path_, OpenMode::ReadWrite, false,
                                    std::chrono::milliseconds(config_.enrolment.db_busy_timeout_ms)));
    if (config_.enrolment.db_max_mib > 0)
      rw_->setMaxSize(std::uint64_t(config_.enrolment.db_max_mib * 1024.0 * 1024.0));
  }
  // The same LocalCatalogue acts objrec-enroll --db FILE runs (objrec/catalogue.hpp): what the service applies is
  // what the tool applies to a file.
  LocalCatalogue catalogue(*rw_, config_);
  EnrolmentOutcome out;
  const std::uint64_t before = ro_.catalogueVersion();
  try {
    switch (c.op) {
      case EnrolmentChange::Op::AddView: {
        AddViewAct act;
        act.object = c.object;
        act.view = c.view;
        act.frames = c.frames;
        act.source = c.source;
        act.viewpoint = c.viewpoint;
        act.replace = c.replace;
        act.register_view = c.register_view;
        const AddedView r = catalogue.addView(act);
        out.added.view_id = r.view_id;
        out.added.points = r.points;
        out.added.replaced = r.replaced;
        out.added.registration.performed = r.registered;
        out.added.registration.fitness = r.fitness;
        out.added.registration.coverage = r.coverage;
        out.added.registration.T_object_input = r.T_object_input;
        out.added.registration.reference_views = r.reference_views.value_or(0);
        break;
      }
      case EnrolmentChange::Op::RemoveView:
      case EnrolmentChange::Op::RemoveObject:
        out.removed_views =
            catalogue.remove(c.object, c.op == EnrolmentChange::Op::RemoveView ? c.view : std::string()).removed_views.value_or(0);
        break;
      case EnrolmentChange::Op::ImportDataset: {
        ImportOptions options;
        options.replace = c.replace;
        options.stop_on_error = c.stop_on_error;
        options.jobs = c.jobs;
        const ImportedDataset r = catalogue.importDataset(c.dataset_dir, options, [](const ImportProgress& p) {
          if (p.done % 25 == 0 || p.done == p.total)
            spdlog::info("event=import_progress done={} total={} imported={} skipped={} failed={}", p.done, p.total,
                         p.imported, p.skipped, p.failed);
        });
        out.imported.files = r.files;
        out.imported.imported = r.imported;
        out.imported.replaced = r.replaced.value_or(0);
        out.imported.skipped = r.skipped;
        out.imported.errors = r.issues.value_or(std::vector<ImportIssue>{});
        out.imported.stopped = r.stopped.value_or(false);
        out.imported.seconds = r.seconds;
        break;
      }
    }
  } catch (...) {
    // A refused change leaves the file as it was; an import stopped half-way keeps the views it committed.
    if (ro_.catalogueVersion() != before) rebuild();
    throw;
  }
  if (ro_.catalogueVersion() != before) rebuild();
  out.catalogue_version = library()->catalogueVersion();
  return out;
}

bool ModelStore::refreshIfChanged() {
  const auto lib = library();
  if (lib && ro_.catalogueVersion() == lib->catalogueVersion()) return false;
  spdlog::info("event=external_change db={} catalogue_version={}: rebuilding the library", path_, ro_.catalogueVersion());
  rebuild();
  return true;
}

std::vector<CatalogueObject> ModelStore::catalogue() {
  std::vector<CatalogueObject> out;
  for (auto& o : ro_.listObjects()) {
    CatalogueObject c;
    c.views = ro_.listViews(o.name);
    c.info = std::move(o);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace objrec::service
