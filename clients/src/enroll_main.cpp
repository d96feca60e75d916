// objrec-enroll: the operator's tool for the model database.
//
//   objrec-enroll --db models.db add --object mug --view front [--viewpoint x,y,z] [--replace] f1.pcd f2.pcd ...
//   objrec-enroll --db models.db import --dataset DIR [--replace] [--jobs N] [--stop-on-error]
//   objrec-enroll --db models.db --dataset DIR     (the short form of import, as scripts outside the project use it)
//   objrec-enroll --db models.db list | show OBJECT [VIEW] | remove OBJECT [VIEW] | export OBJECT VIEW OUT.pcd
//   objrec-enroll --db models.db reindex | check
//   objrec-enroll --db models.db add-primitive --object pipe (--cylinder RADIUS[,LENGTH] | --box A,B,C) [--replace]
//   objrec-enroll [--config FILE] print-config
//
// Results go to stdout (text, or JSON with --json), logs and progress to stderr. Only `add`, `import` and
// `add-primitive` create a missing database file: for the other commands a missing file is an error (exit 3), so that a typo in the
// path never silently creates an empty database.
//
// The target is --db (a local file) or --service (a running objrec-service over DDS, objrec::Client):
//   objrec-enroll --service [--domain N] [--interface lo] [--timeout-ms T] add|import|list|show|remove ...
// add sends the frames (read here) to the service; import names a dataset folder on the service's host (the
// path is sent as given); list and show read the service's catalogue topic; remove removes a view or an object.
// The service applies each change atomically before it replies; a recognition sent after the reply sees it.
// export, reindex, check and add-primitive work on a database file only (a service on that file republishes its
// catalogue when it next polls the file's version). No service in time: exit code 7.
//
// Both targets are one objrec::Catalogue (objrec/catalogue.hpp): LocalCatalogue on the file, RemoteCatalogue on the
// service. Each act has one printer, so the same act prints the same JSON and text on either; keys only the file
// knows are left out over DDS (listed above cmdAdd).
#include "cli_common.hpp"

#include "objrec/client.hpp"
#include "objrec/remote_catalogue.hpp"

#include "objrec/catalogue.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/dds/dds_config.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/error.hpp"
#include "objrec/model_db.hpp"
#include "objrec/view_builder.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <sqlite3.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using objrec::Error;
using objrec::ErrorCode;
using ojson = nlohmann::ordered_json;

struct GlobalOptions {
  std::string db;
  std::string config;
  bool verbose = false;
  bool json = false;
  // --service
  bool service = false;
  int domain = 0;
  std::string interface;
  std::string security;  // DDS Security identity folder
  int timeout_ms = 60000;
};

struct AddOptions {
  std::string object, view, viewpoint;
  bool replace = false;
  bool register_view = false;
  std::vector<std::string> frames;
};

struct ImportCliOptions {
  std::string dataset;
  bool replace = false;
  bool stop_on_error = false;
  int jobs = 0;
};

struct PrimitiveOptions {
  std::string object, cylinder, box;
  bool replace = false;
};

struct NameArgs {
  std::string object, view, out;
};

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

ojson vecJson(const Eigen::Vector3f& v) {
  if (!v.allFinite()) return nullptr;
  return ojson::array({double(v.x()), double(v.y()), double(v.z())});
}

std::string vecText(const Eigen::Vector3f& v) {
  if (!v.allFinite()) return "unknown";
  return "[" + fixed(v.x(), 4) + ", " + fixed(v.y(), 4) + ", " + fixed(v.z(), 4) + "]";
}

// Opens the database named by --db. `create`: only add and import may create the file.
objrec::ModelDatabase openDatabase(const GlobalOptions& g, const std::string& command, objrec::OpenMode mode, bool create) {
  if (g.db.empty()) throw Error(ErrorCode::InvalidInput, "'" + command + "' needs --db FILE (the model database)");
  std::error_code ec;
  if (!create && !fs::exists(g.db, ec))
    throw Error(ErrorCode::NotFound, "model database " + g.db +
                                         " does not exist (only 'add' and 'import' create one; check the path)");
  return objrec::ModelDatabase::open(g.db, mode, create);
}

// For add and import, which may create the database: when this run created the file but stored nothing (the
// view was refused, every file of the dataset failed), the new empty file is removed again, so that a failed
// first enrolment does not leave an empty database behind that later commands would accept.
class NewDatabaseGuard {
 public:
  explicit NewDatabaseGuard(const std::string& path) : path_(path) {
    std::error_code ec;
    created_ = !path.empty() && !fs::exists(path, ec);
  }
  /// Call with the database closed.
  void cleanUpIfEmpty() {
    if (!created_) return;
    created_ = false;
    try {
      {
        auto db = objrec::ModelDatabase::open(path_, objrec::OpenMode::ReadOnly);
        if (db.catalogueVersion() != 0) return;
      }
      std::error_code ec;
      for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path_ + suffix, ec);
      spdlog::debug("removed the new empty database {}", path_);
    } catch (const std::exception&) {
      // leave it: it is not ours to judge any more
    }
  }

 private:
  std::string path_;
  bool created_ = false;
};

// ---- progress of long imports: count, rate, ETA on stderr --------------------------------------------------

class ImportProgressPrinter {
 public:
  ImportProgressPrinter() : tty_(isatty(STDERR_FILENO) == 1) {}
  ~ImportProgressPrinter() { finish(); }

  void operator()(const objrec::ImportProgress& p) {
    const bool last = p.done == p.total;
    const double since = p.elapsed_s - last_print_s_;
    // A terminal gets a line updated in place a few times a second; a log file one line every few seconds.
    if (!last && since < (tty_ ? 0.2 : 5.0)) return;
    last_print_s_ = p.elapsed_s;
    const std::size_t built = p.imported + p.failed;
    const double rate = p.elapsed_s > 0 ? double(built) / p.elapsed_s : 0.0;
    std::string eta = "?";
    if (rate > 0) eta = fixed(double(p.total - p.done) / rate, 0) + " s";
    char line[512];
    std::snprintf(line, sizeof line, "[%zu/%zu] %zu imported, %zu skipped, %zu failed, %.1f views/s, ETA %s  %s", p.done,
                  p.total, p.imported, p.skipped, p.failed, rate, eta.c_str(),
                  fs::path(p.file).parent_path().filename().string().append("/").append(fs::path(p.file).filename().string()).c_str());
    if (tty_) {
      std::fprintf(stderr, "\r\033[K%s", line);
      open_line_ = true;
    } else {
      std::fprintf(stderr, "objrec-enroll: %s\n", line);
    }
    std::fflush(stderr);
  }

  void finish() {
    if (open_line_) std::fprintf(stderr, "\n");
    open_line_ = false;
  }

 private:
  bool tty_;
  bool open_line_ = false;
  double last_print_s_ = -1e9;
};

// ---- the target: the database file (--db) or a running objrec-service (--service) --------------------------

std::unique_ptr<objrec::Client> connect(const GlobalOptions& g) {
  if (g.timeout_ms < 1) throw Error(ErrorCode::InvalidInput, "--timeout-ms must be >= 1");
  objrec::ClientOptions o;
  o.domain = g.domain;
  o.network_interface = g.interface;
  o.security_folder = objrec::dds::chooseSecurityFolder(g.security, g.config);
  o.fleet = objrec::fleetOptionsFromConfig(g.config);
  o.discovery_timeout = std::chrono::milliseconds(std::min(g.timeout_ms, 10000));
  auto client = std::make_unique<objrec::Client>(o);
  if (!client->waitForService(o.discovery_timeout))
    throw Error(ErrorCode::Timeout, "no objrec-service found on domain " + std::to_string(g.domain) + " within " +
                                        std::to_string(o.discovery_timeout.count()) + " ms" +
                                        (g.interface.empty() ? "" : " (interface " + g.interface + ")"));
  return client;
}

// One objrec::Catalogue with what it works on: LocalCatalogue on the file opened with `mode` (only add and import
// create it), or RemoteCatalogue on the service. Every act below goes through `catalogue`, so the same act prints
// the same output on either target.
struct Target {
  std::optional<objrec::ModelDatabase> db;
  std::unique_ptr<objrec::Client> client;
  std::unique_ptr<objrec::Catalogue> catalogue;
  objrec::Catalogue* operator->() { return catalogue.get(); }
};

std::unique_ptr<Target> openTarget(const GlobalOptions& g, const objrec::Config& config, const std::string& command,
                                   objrec::OpenMode mode, bool create) {
  auto t = std::make_unique<Target>();
  if (g.service) {
    t->client = connect(g);
    t->catalogue = std::make_unique<objrec::RemoteCatalogue>(*t->client, std::chrono::milliseconds(g.timeout_ms),
                                                             std::chrono::milliseconds(std::min(g.timeout_ms, 3000)));
  } else {
    t->db.emplace(openDatabase(g, command, mode, create));
    t->catalogue = std::make_unique<objrec::LocalCatalogue>(*t->db, config);
  }
  return t;
}

// ---- the acts: one printer each, for both targets -------------------------------------------------------------
// JSON keys a target cannot know (the service's reply and catalogue topic do not carry them) are left out, never
// printed as null: add's registration.reference_views; import's replaced and stopped; list's primitive of an object
// without views; show's has_normals, voxel_size, viewpoint, source and descriptors; remove's removed_views and
// primitive for a whole object. import's `errors` is [{file, error, code}] from a file and [message] from a
// service, as before; `error_messages` ([message], both) is the canonical one.

int cmdAdd(const GlobalOptions& g, const objrec::Config& config, const AddOptions& a) {
  objrec::AddViewAct act;
  act.object = a.object;
  act.view = a.view;
  act.replace = a.replace;
  act.register_view = a.register_view;
  if (!a.viewpoint.empty()) {
    const auto v = objrec::cli::parseNumbers("--viewpoint", a.viewpoint, 3);
    act.viewpoint = Eigen::Vector3f(float(v[0]), float(v[1]), float(v[2]));
  }
  // Read every frame before touching the target: a bad file must not leave a new empty database behind.
  for (const auto& f : a.frames) {
    act.frames.push_back(objrec::loadCloudChecked(f, config.recognition.input));
    std::error_code ec;
    const fs::path abs = fs::absolute(f, ec);
    act.source += (act.source.empty() ? "" : ";") + (ec ? f : abs.lexically_normal().string());
    spdlog::debug("read {}: {} points", f, act.frames.back().size());
  }
  NewDatabaseGuard guard(g.service ? std::string() : g.db);
  objrec::AddedView r;
  try {
    auto target = openTarget(g, config, "add", objrec::OpenMode::ReadWrite, true);
    r = (*target)->addView(act);
  } catch (...) {
    guard.cleanUpIfEmpty();
    throw;
  }
  const Eigen::Isometry3d& T = r.T_object_input;
  if (g.json) {
    ojson j;
    j["object"] = r.object;
    j["view"] = r.view;
    j["view_id"] = r.view_id;
    j["points"] = r.points;
    j["frames"] = r.frames;
    j["replaced"] = r.replaced;
    ojson reg;
    reg["performed"] = r.registered;
    if (r.registered) {
      const Eigen::Quaterniond q(T.rotation());
      reg["fitness"] = r.fitness;
      reg["coverage"] = r.coverage;
      if (r.reference_views) reg["reference_views"] = *r.reference_views;
      reg["T_object_input"] = {{"t", {T.translation().x(), T.translation().y(), T.translation().z()}},
                               {"q", {q.x(), q.y(), q.z(), q.w()}}};
    }
    j["registration"] = std::move(reg);
    j["catalogue_version"] = r.catalogue_version;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << (r.replaced ? "replaced" : "stored") << " view " << r.object << "/" << r.view << " (id " << r.view_id
              << ", " << r.points << " points from " << r.frames << " frame(s)); catalogue version "
              << r.catalogue_version << "\n";
    if (r.registered) {
      const double angle = Eigen::AngleAxisd(T.rotation()).angle() * 180.0 / M_PI;
      std::cout << "registered to "
                << (r.reference_views ? std::to_string(*r.reference_views) + " enrolled view(s)" : "the enrolled views")
                << ": fitness " << fixed(r.fitness, 3) << ", coverage " << fixed(r.coverage, 3) << "; frames moved by "
                << fixed(T.translation().norm(), 4) << " m and " << fixed(angle, 2) << " deg\n";
    }
  }
  return 0;
}

int cmdImport(const GlobalOptions& g, const objrec::Config& config, const ImportCliOptions& o) {
  if (o.jobs < 0) throw Error(ErrorCode::InvalidInput, "--jobs must be >= 0 (0 = all cores)");
  if (!g.service) {
    // Check the folder before creating a database for it (a service checks the path on its own host).
    std::error_code ec;
    if (!fs::is_directory(fs::path(o.dataset) / "models", ec)) {
      if (!fs::exists(o.dataset, ec)) throw Error(ErrorCode::NotFound, "dataset folder '" + o.dataset + "' does not exist");
      throw Error(ErrorCode::NotFound, "dataset folder '" + o.dataset + "' has no models/ folder (see docs/dataset-format.md)");
    }
  }
  objrec::ImportOptions options;
  options.replace = o.replace;
  options.stop_on_error = o.stop_on_error;
  options.jobs = o.jobs;
  NewDatabaseGuard guard(g.service ? std::string() : g.db);
  objrec::ImportedDataset r;
  try {
    auto target = openTarget(g, config, "import", objrec::OpenMode::ReadWrite, true);
    ImportProgressPrinter printer;
    r = (*target)->importDataset(o.dataset, options, [&](const objrec::ImportProgress& p) { printer(p); });
  } catch (...) {
    guard.cleanUpIfEmpty();
    throw;
  }
  guard.cleanUpIfEmpty();
  for (const auto& e : r.error_messages) spdlog::error("{}", e);
  if (r.stopped.value_or(false)) spdlog::error("import stopped at the first error (--stop-on-error)");
  if (g.json) {
    ojson j;
    j["files"] = r.files;
    j["imported"] = r.imported;
    if (r.replaced) j["replaced"] = *r.replaced;
    j["skipped"] = r.skipped;
    j["failed"] = r.failed;
    if (r.stopped) j["stopped"] = *r.stopped;
    j["seconds"] = std::round(r.seconds * 100) / 100;
    if (r.issues) {
      ojson errors = ojson::array();
      for (const auto& e : *r.issues)
        errors.push_back({{"file", e.file}, {"error", e.message}, {"code", objrec::exitCodeFor(e.code)}});
      j["errors"] = std::move(errors);
    } else {
      j["errors"] = r.error_messages;
    }
    j["error_messages"] = r.error_messages;
    j["catalogue_version"] = r.catalogue_version;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "imported " << r.imported << " view(s)"
              << (r.replaced ? " (" + std::to_string(*r.replaced) + " replaced)" : std::string()) << ", skipped "
              << r.skipped << " already enrolled, " << r.failed << " failed, of " << r.files << " file(s) in "
              << fixed(r.seconds, 1) << " s; catalogue version " << r.catalogue_version << "\n";
  }
  if (r.failure) throw Error(*r.failure, r.failure_message);
  return 0;
}

// {"shape": "cylinder", "radius": R, "length": L or null} / {"shape": "box", "sides": [a, b, c]}; null for views.
ojson primitiveJson(const std::optional<objrec::Primitive>& p) {
  if (!p) return nullptr;
  if (p->shape == objrec::PrimitiveShape::Box)
    return {{"shape", "box"}, {"sides", {p->sides.x(), p->sides.y(), p->sides.z()}}};
  return {{"shape", "cylinder"}, {"radius", p->radius}, {"length", p->length > 0 ? ojson(p->length) : ojson(nullptr)}};
}

// The SHAPE column of `list`: "views", "cylinder:r=0.05,l=1.2" (l only when given), "box:0.4x0.3x0.2" [m];
// "unknown" for an object without views on a service (the catalogue topic does not carry shapes).
std::string shapeText(const objrec::ObjectSummary& o) {
  if (!o.shape_known) return "unknown";
  const auto& p = o.primitive;
  if (!p) return "views";
  const auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return std::string(buf);
  };
  if (p->shape == objrec::PrimitiveShape::Box)
    return "box:" + num(p->sides.x()) + "x" + num(p->sides.y()) + "x" + num(p->sides.z());
  return "cylinder:r=" + num(p->radius) + (p->length > 0 ? ",l=" + num(p->length) : "");
}

int cmdList(const GlobalOptions& g, const objrec::Config& config) {
  auto target = openTarget(g, config, "list", objrec::OpenMode::ReadOnly, false);
  const objrec::CatalogueList list = (*target)->list();
  if (g.json) {
    ojson arr = ojson::array();
    for (const auto& o : list.objects) {
      ojson j = {{"object", o.name}, {"views", o.views}, {"points", o.points}, {"created_at", o.created_at}};
      if (o.shape_known) j["primitive"] = primitiveJson(o.primitive);
      arr.push_back(std::move(j));
    }
    std::cout << arr.dump() << "\n";
    return 0;
  }
  std::printf("%-28s %6s %10s  %-20s  %s\n", "OBJECT", "VIEWS", "POINTS", "CREATED", "SHAPE");
  for (const auto& o : list.objects)
    std::printf("%-28s %6zu %10zu  %-20s  %s\n", o.name.c_str(), o.views, o.points, o.created_at.c_str(),
                shapeText(o).c_str());
  std::printf("%zu object(s), catalogue version %llu\n", list.objects.size(), (unsigned long long)list.catalogue_version);
  return 0;
}

std::string descriptorsText(const objrec::ShownView& v) {
  if (!v.descriptors) return "-";
  std::string s;
  for (const auto& d : *v.descriptors) {
    if (!s.empty()) s += " ";
    s += d.kind == "fpfh" ? "fpfh@" + fixed(d.radius * 1000, 1) + "mm:" + std::to_string(d.count) : d.kind;
  }
  return s.empty() ? "none" : s;
}

ojson viewJson(const objrec::ShownView& v) {
  ojson j;
  j["id"] = v.id;
  j["object"] = v.object;
  j["view"] = v.view;
  j["points"] = v.points;
  if (v.has_normals) j["has_normals"] = *v.has_normals;
  j["frames"] = v.frames;
  if (v.voxel_size) j["voxel_size"] = *v.voxel_size;
  if (v.viewpoint) j["viewpoint"] = vecJson(*v.viewpoint);
  if (v.source) j["source"] = *v.source;
  j["added_at"] = v.added_at;
  if (v.descriptors) {
    ojson d = ojson::array();
    for (const auto& x : *v.descriptors) d.push_back({{"kind", x.kind}, {"radius", x.radius}, {"dim", x.dim}, {"count", x.count}});
    j["descriptors"] = std::move(d);
  }
  return j;
}

int cmdShow(const GlobalOptions& g, const objrec::Config& config, const NameArgs& n) {
  auto target = openTarget(g, config, "show", objrec::OpenMode::ReadOnly, false);
  const objrec::ShownObject s = (*target)->show(n.object, n.view);
  if (s.primitive) {
    if (g.json) std::cout << ojson({{"object", s.object}, {"primitive", primitiveJson(s.primitive)}, {"views", ojson::array()}}).dump() << "\n";
    else std::cout << "object " << s.object << ": primitive " << objrec::describe(*s.primitive) << ", no views\n";
    return 0;
  }
  if (n.view.empty()) {
    if (g.json) {
      ojson arr = ojson::array();
      for (const auto& v : s.views) arr.push_back(viewJson(v));
      std::cout << arr.dump() << "\n";
      return 0;
    }
    std::printf("%6s  %-24s %7s %6s %8s  %-20s  %s\n", "ID", "VIEW", "POINTS", "FRAMES", "VOXEL", "ADDED", "DESCRIPTORS");
    for (const auto& v : s.views) {
      const std::string voxel = v.voxel_size ? fixed(*v.voxel_size * 1000.0, 1) + "mm" : std::string("-");
      std::printf("%6lld  %-24s %7zu %6d %9s  %-20s  %s\n", (long long)v.id, v.view.c_str(), v.points, v.frames,
                  voxel.c_str(), v.added_at.c_str(), descriptorsText(v).c_str());
    }
    std::printf("object %s: %zu view(s)\n", s.object.c_str(), s.views.size());
    return 0;
  }
  const objrec::ShownView& v = s.views.front();
  if (g.json) {
    std::cout << viewJson(v).dump() << "\n";
    return 0;
  }
  const std::string unknown = "unknown (not published by the service)";
  std::cout << "object:      " << v.object << "\nview:        " << v.view << "\nid:          " << v.id
            << "\npoints:      " << v.points
            << (v.has_normals ? (*v.has_normals ? " (with normals)" : " (no normals)") : "")
            << "\nframes:      " << v.frames
            << "\nvoxel size:  " << (v.voxel_size ? fixed(*v.voxel_size * 1000.0, 2) + " mm" : unknown)
            << "\nviewpoint:   " << (v.viewpoint ? vecText(*v.viewpoint) : unknown)
            << "\nsource:      " << (v.source ? *v.source : unknown) << "\nadded at:    " << v.added_at
            << "\ndescriptors: " << (v.descriptors ? descriptorsText(v) : unknown) << "\n";
  return 0;
}

int cmdRemove(const GlobalOptions& g, const objrec::Config& config, const NameArgs& n) {
  auto target = openTarget(g, config, "remove", objrec::OpenMode::ReadWrite, false);
  const objrec::Removal r = (*target)->remove(n.object, n.view);
  if (g.json) {
    ojson j;
    j["object"] = r.object;
    j["view"] = r.view.empty() ? ojson(nullptr) : ojson(r.view);
    if (r.removed_views) j["removed_views"] = *r.removed_views;
    if (r.view.empty() && r.primitive) j["primitive"] = primitiveJson(*r.primitive);
    j["catalogue_version"] = r.catalogue_version;
    std::cout << j.dump() << "\n";
    return 0;
  }
  if (!r.view.empty()) std::cout << "removed view " << r.object << "/" << r.view;
  else if (r.primitive && *r.primitive) std::cout << "removed primitive " << r.object << " (" << objrec::describe(**r.primitive) << ")";
  else if (r.removed_views) std::cout << "removed object " << r.object << " with " << *r.removed_views << " view(s)";
  else std::cout << "removed object " << r.object;
  std::cout << "; catalogue version " << r.catalogue_version << "\n";
  return 0;
}

// ---- split: a database in shards by object (issue 15 section 3) ---------------------------------------------

struct SplitOptions {
  int shards = 2;
  std::string out;  ///< folder for shard-K-of-N.db
};

// SQLite's own copy of a database (consistent with its WAL, whatever another connection does meanwhile).
void sqliteExec(const std::string& db_path, const std::string& sql, int flags) {
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(db_path.c_str(), &db, flags, nullptr);
  char* err = nullptr;
  if (rc == SQLITE_OK) rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string what = err ? err : (db ? sqlite3_errmsg(db) : "cannot open");
  sqlite3_free(err);
  sqlite3_close(db);
  if (rc != SQLITE_OK) throw Error(ErrorCode::Database, db_path + ": " + what + " (" + sql.substr(0, 40) + ")");
}

std::string sqlQuoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// Objects to shards: most views first (then by name), each to the shard with the fewest views so far (then the
// fewest objects, then the lowest K). Deterministic: the same database gives the same split.
std::vector<std::vector<objrec::ObjectInfo>> assignShards(std::vector<objrec::ObjectInfo> objects, int n) {
  std::sort(objects.begin(), objects.end(), [](const objrec::ObjectInfo& a, const objrec::ObjectInfo& b) {
    return a.view_count != b.view_count ? a.view_count > b.view_count : a.name < b.name;
  });
  std::vector<std::vector<objrec::ObjectInfo>> shards(static_cast<std::size_t>(n));
  std::vector<std::size_t> views(static_cast<std::size_t>(n), 0);
  for (auto& o : objects) {
    std::size_t k = 0;
    for (std::size_t i = 1; i < shards.size(); ++i)
      if (views[i] < views[k] || (views[i] == views[k] && shards[i].size() < shards[k].size())) k = i;
    views[k] += o.view_count;
    shards[k].push_back(std::move(o));
  }
  return shards;
}

int cmdSplit(const GlobalOptions& g, const SplitOptions& o) {
  if (o.shards < 1 || o.shards > 4096) throw Error(ErrorCode::InvalidInput, "--shards must be 1..4096, not " + std::to_string(o.shards));
  if (o.out.empty()) throw Error(ErrorCode::InvalidInput, "split needs --out DIR (the folder for the shard files)");
  std::vector<objrec::ObjectInfo> objects;
  {
    auto db = openDatabase(g, "split", objrec::OpenMode::ReadOnly, false);
    objects = db.listObjects();
  }
  if (objects.size() < std::size_t(o.shards))
    throw Error(ErrorCode::InvalidInput, std::to_string(o.shards) + " shards need at least as many objects; " + g.db + " holds " +
                                             std::to_string(objects.size()));
  const auto shards = assignShards(objects, o.shards);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw Error(ErrorCode::Io, "cannot create " + o.out + ": " + ec.message());
  std::vector<std::string> files;
  for (int k = 1; k <= o.shards; ++k) {
    const std::string file = (fs::path(o.out) / ("shard-" + std::to_string(k) + "-of-" + std::to_string(o.shards) + ".db")).string();
    if (fs::exists(file, ec)) throw Error(ErrorCode::InvalidInput, file + " exists; remove it or give another --out");
    files.push_back(file);
  }
  ojson report = ojson::array();
  for (std::size_t k = 0; k < shards.size(); ++k) {
    // A copy of the whole file, then the other shards' objects removed: the views keep their ids, points and
    // stored descriptors, so each shard recognises its objects exactly as the whole database does.
    sqliteExec(g.db, "VACUUM INTO " + sqlQuoted(files[k]), SQLITE_OPEN_READONLY);
    std::set<std::string> keep;
    std::size_t views = 0;
    for (const auto& obj : shards[k]) {
      keep.insert(obj.name);
      views += obj.view_count;
    }
    {
      auto db = objrec::ModelDatabase::open(files[k], objrec::OpenMode::ReadWrite, false);
      for (const auto& obj : objects)
        if (!keep.count(obj.name)) db.removeObject(obj.name);
    }
    sqliteExec(files[k], "VACUUM", SQLITE_OPEN_READWRITE);
    const std::string shard = std::to_string(k + 1) + "/" + std::to_string(o.shards);
    ojson names = ojson::array();
    for (const auto& n : keep) names.push_back(n);
    report.push_back({{"shard", shard}, {"file", files[k]}, {"objects", keep.size()}, {"views", views}, {"object_names", names}});
    if (!g.json)
      std::printf("shard %-7s %4zu object(s) %6zu view(s)  %s\n", shard.c_str(), keep.size(), views, files[k].c_str());
  }
  if (g.json) std::cout << report.dump() << "\n";
  else
    std::printf("serve each with objrec-service --db FILE --shard K/%d (one or more instances per shard)\n", o.shards);
  return 0;
}

int cmdAddPrimitive(const GlobalOptions& g, const objrec::Config& config, const PrimitiveOptions& o) {
  objrec::Primitive p;
  if (!o.cylinder.empty()) {
    const auto v = objrec::cli::parseNumbers("--cylinder", o.cylinder, 0);
    if (v.size() > 2)
      throw Error(ErrorCode::InvalidInput, "--cylinder '" + o.cylinder + "': expected RADIUS or RADIUS,LENGTH in metres, got " +
                                               std::to_string(v.size()) + " numbers");
    p = objrec::Primitive::cylinder(v[0], v.size() == 2 ? v[1] : 0.0);
    if (v.size() == 2 && !(v[1] > 0))  // 0 means "not given" to the store: refuse it here as a given length
      throw Error(ErrorCode::InvalidInput, "--cylinder '" + o.cylinder + "': the length must be > 0 m (leave it out if unknown)");
  } else if (!o.box.empty()) {
    const auto v = objrec::cli::parseNumbers("--box", o.box, 3);
    p = objrec::Primitive::box(v[0], v[1], v[2]);
  } else {
    throw Error(ErrorCode::InvalidInput, "add-primitive needs --cylinder RADIUS[,LENGTH] or --box A,B,C (metres)");
  }
  NewDatabaseGuard guard(g.service ? std::string() : g.db);
  objrec::AddedPrimitive r;
  try {
    auto target = openTarget(g, config, "add-primitive", objrec::OpenMode::ReadWrite, true);
    r = (*target)->addPrimitive(o.object, p, o.replace);
  } catch (...) {
    guard.cleanUpIfEmpty();
    throw;
  }
  if (g.json) {
    std::cout << ojson({{"object", r.object}, {"object_id", r.object_id}, {"primitive", primitiveJson(r.primitive)},
                        {"replaced", r.replaced}, {"catalogue_version", r.catalogue_version}})
                     .dump()
              << "\n";
  } else {
    std::cout << (r.replaced ? "replaced" : "stored") << " primitive " << r.object << " (id " << r.object_id << ", "
              << objrec::describe(r.primitive) << "); catalogue version " << r.catalogue_version << "\n";
  }
  return 0;
}

int cmdExport(const GlobalOptions& g, const objrec::Config& config, const NameArgs& n) {
  auto db = openDatabase(g, "export", objrec::OpenMode::ReadOnly, false);
  objrec::Enroller enroller(db, config);
  enroller.exportView(n.object, n.view, n.out);
  std::cout << "wrote view " << n.object << "/" << n.view << " to " << n.out << "\n";
  return 0;
}

int cmdReindex(const GlobalOptions& g, const objrec::Config& config, int jobs) {
  if (jobs < 0) throw Error(ErrorCode::InvalidInput, "--jobs must be >= 0 (0 = all cores)");
  auto db = openDatabase(g, "reindex", objrec::OpenMode::ReadWrite, false);
  objrec::Enroller enroller(db, config);
  const auto report = enroller.reindex(jobs, [](std::size_t done, std::size_t total) {
    if (done % 50 == 0 || done == total) spdlog::info("re-described {}/{} views", done, total);
  });
  for (const auto& w : report.warnings) spdlog::warn("{}", w);
  std::cout << "re-described " << report.views << " view(s), " << report.changed << " changed, in "
            << fixed(report.seconds, 1) << " s\n";
  return 0;
}

int cmdCheck(const GlobalOptions& g, const objrec::Config& config) {
  auto db = openDatabase(g, "check", objrec::OpenMode::ReadOnly, false);
  objrec::Enroller enroller(db, config);
  const auto report = enroller.check();
  if (g.json) {
    ojson j;
    j["ok"] = report.ok();
    j["problems"] = report.problems;
    j["warnings"] = report.warnings;
    std::cout << j.dump() << "\n";
  } else {
    for (const auto& p : report.problems) std::cout << "problem: " << p << "\n";
    for (const auto& w : report.warnings) std::cout << "warning: " << w << "\n";
    std::cout << (report.ok() ? "ok" : std::to_string(report.problems.size()) + " problem(s)") << " ("
              << report.warnings.size() << " warning(s)): " << g.db << "\n";
  }
  return report.ok() ? 0 : objrec::exitCodeFor(ErrorCode::Database);
}

}  // namespace

int main(int argc, char** argv) {
  objrec::cli::setupLogging("objrec-enroll");
  CLI::App app{"objrec-enroll: add, import, inspect and maintain the objects of an objrec model database"};
  app.footer(objrec::cli::exitCodeHelp());
  app.require_subcommand(0, 1);  // none: the short form --dataset DIR (import)
  app.fallthrough();  // global options may also follow the command

  GlobalOptions g;
  app.add_option("--db", g.db, "model database file (SQLite); created by 'add' and 'import' only");
  app.add_option("--config", g.config, "YAML config (see print-config); default: the documented defaults");
  app.add_flag("-v,--verbose", g.verbose, "debug logging on stderr");
  app.add_flag("--json", g.json, "print results as JSON instead of text");
  app.add_flag("--service", g.service, "talk to a running objrec-service over DDS instead of a database file");
  app.add_option("--domain", g.domain, "with --service: the service's DDS domain")->capture_default_str();
  app.add_option("--interface", g.interface, "with --service: network interface for DDS ('lo' = loopback only)");
  app.add_option("--security", g.security,
                 "with --service: DDS Security identity folder (scripts/make-security.sh DIR: DIR/enroller); "
                 "default: --config's dds.security");
  app.add_option("--timeout-ms", g.timeout_ms, "with --service: how long to wait for a reply")->capture_default_str();
  std::string short_dataset;
  app.add_option("--dataset", short_dataset, "without a command: import this dataset folder (= import --dataset DIR)");

  AddOptions add;
  auto* add_cmd = app.add_subcommand("add", "build one view from frames of one viewpoint and store it");
  add_cmd->add_option("--object", add.object, "object name")->required();
  add_cmd->add_option("--view", add.view, "view name, unique within the object")->required();
  add_cmd->add_option("--viewpoint", add.viewpoint, "sensor origin x,y,z [m] in the frames' frame (default: the PCD VIEWPOINT)");
  add_cmd->add_flag("--replace", add.replace, "replace an existing view of that name");
  add_cmd->add_flag("--register", add.register_view,
                    "register the view to the object's enrolled views first (enrolment.register_to_object)");
  add_cmd->add_option("frames", add.frames, "frame files (.pcd/.ply) of one viewpoint, in the object frame")->required();

  ImportCliOptions imp;
  auto* import_cmd = app.add_subcommand("import", "import every models/<object>/<view>.pcd|.ply of a dataset folder");
  import_cmd->add_option("--dataset", imp.dataset, "dataset folder (docs/dataset-format.md)")->required();
  import_cmd->add_flag("--replace", imp.replace, "rebuild and replace views that exist (default: skip them)");
  import_cmd->add_flag("--stop-on-error", imp.stop_on_error, "stop at the first bad file (default: report it, go on)");
  import_cmd->add_option("--jobs", imp.jobs, "threads building views; 0 = all cores (default)");

  auto* list_cmd = app.add_subcommand("list", "list the objects with their view counts");

  NameArgs show;
  auto* show_cmd = app.add_subcommand("show", "show an object's views, or one view");
  show_cmd->add_option("object", show.object, "object name")->required();
  show_cmd->add_option("view", show.view, "view name");

  NameArgs rm;
  auto* remove_cmd = app.add_subcommand("remove", "remove a view, or an object with all its views");
  remove_cmd->add_option("object", rm.object, "object name")->required();
  remove_cmd->add_option("view", rm.view, "view name (omit to remove the whole object)");

  NameArgs ex;
  auto* export_cmd = app.add_subcommand("export", "write a view's points and normals (object frame) as PCD or PLY");
  export_cmd->add_option("object", ex.object, "object name")->required();
  export_cmd->add_option("view", ex.view, "view name")->required();
  export_cmd->add_option("out", ex.out, "output file, .pcd or .ply")->required();

  int reindex_jobs = 0;
  auto* reindex_cmd = app.add_subcommand("reindex", "recompute every view's descriptors for the current config");
  reindex_cmd->add_option("--jobs", reindex_jobs, "threads; 0 = all cores (default)");

  PrimitiveOptions prim;
  auto* prim_cmd = app.add_subcommand("add-primitive", "enrol a parametric primitive (a cylinder or a box of known size; no views)");
  prim_cmd->add_option("--object", prim.object, "object name (not a view-based object's)")->required();
  auto* cyl_opt = prim_cmd->add_option("--cylinder", prim.cylinder, "RADIUS[,LENGTH] [m]: a cylinder (length optional)");
  auto* box_opt = prim_cmd->add_option("--box", prim.box, "A,B,C [m]: a box's three sides (object x, y, z)");
  cyl_opt->excludes(box_opt);
  prim_cmd->add_flag("--replace", prim.replace, "replace the shape of an existing primitive of that name");

  SplitOptions split;
  auto* split_cmd = app.add_subcommand("split", "split the database into shards by object, balanced by views (objrec-service --shard K/N)");
  split_cmd->add_option("--shards", split.shards, "number of shards N")->required();
  split_cmd->add_option("--out", split.out, "folder for the files shard-K-of-N.db (created; existing files are not overwritten)")->required();

  auto* check_cmd = app.add_subcommand("check", "check the file's integrity and the descriptors against the config");
  auto* print_cmd = app.add_subcommand("print-config", "print the effective config, every key documented");

  return objrec::cli::run(app, argc, argv, [&]() -> int {
    objrec::cli::setVerbose(g.verbose);
    const objrec::Config config = objrec::cli::loadConfigOrDefaults(g.config);
    objrec::validateConfig(config);
    const bool short_import = app.get_subcommands().empty();
    if (short_import) {
      if (short_dataset.empty())
        throw Error(ErrorCode::InvalidInput, "a command is needed (add, import, list, show, remove, export, reindex, "
                                             "check, split, add-primitive, print-config), or --dataset DIR to import a "
                                             "dataset folder");
      imp.dataset = short_dataset;
    } else if (!short_dataset.empty()) {
      throw Error(ErrorCode::InvalidInput, "--dataset before the command is the short form of import; give it after "
                                           "'import', or give no command");
    }
    if (*print_cmd) {
      std::cout << objrec::configToYaml(config, true);
      std::cout << objrec::dds::ddsFileSettingsToYaml(
          g.config.empty() ? objrec::dds::DdsFileSettings{} : objrec::dds::loadDdsFileSettings(g.config), true);
      return 0;
    }
    if (g.service && !g.db.empty()) throw Error(ErrorCode::InvalidInput, "give either --db FILE or --service, not both");
    // The catalogue's acts, on the file or on the service (the same code, the same output).
    if (*add_cmd) return cmdAdd(g, config, add);
    if (*import_cmd || short_import) return cmdImport(g, config, imp);
    if (*list_cmd) return cmdList(g, config);
    if (*show_cmd) return cmdShow(g, config, show);
    if (*remove_cmd) return cmdRemove(g, config, rm);
    if (g.service) {
      if (*prim_cmd)
        throw Error(ErrorCode::InvalidInput, "add-primitive works on a database file only (--db FILE); a service on "
                                             "that file publishes the primitive when it next polls the file");
      throw Error(ErrorCode::InvalidInput, "export, reindex, check and split work on a database file only (--db FILE)");
    }
    if (*export_cmd) return cmdExport(g, config, ex);
    if (*reindex_cmd) return cmdReindex(g, config, reindex_jobs);
    if (*check_cmd) return cmdCheck(g, config);
    if (*split_cmd) return cmdSplit(g, split);
    if (*prim_cmd) return cmdAddPrimitive(g, config, prim);
    throw Error(ErrorCode::Internal, "no command handled");
  });
}
