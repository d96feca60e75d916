// The DDS modes of the command-line tools, run as processes against the real service:
// objrec-recognize without --db, objrec-enroll --service.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <thread>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 196;
constexpr int kNoServiceDomain = kDomainBase + 15;  // no test of this executable starts a service there
const Watchdog watchdog(std::chrono::seconds(150));

std::vector<std::vector<std::string>> csvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& line : lines(text)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

class DdsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    service = std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
    Client probe(clientOptions(domain));
    ASSERT_TRUE(probe.waitForService(20s)) << service->log();
  }
  void TearDown() override {
    expectCleanStop(service);
  }
  std::string dds() const { return " --domain " + std::to_string(domain) + " --interface lo"; }
  ProcessResult enroll(const std::string& args) {
    return runProcess(std::string(OBJREC_ENROLL_EXE) + " --service" + dds() + " " + args, tmp.path());
  }

  TempDir tmp{"cli"};
  std::string dataset;
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(DdsCli, RecognizeOverDdsPrintsWhatOfflineRecognitionPrints) {
  std::string files;
  for (const Query& q : readQueries(dataset)) files += " " + itest::q(q.file);
  const ProcessResult off = runProcess(std::string(OBJREC_RECOGNIZE_EXE) + " --db " + q(tmp / "models.db") +
                                           " --threads 1 --csv " + q(tmp / "offline.csv") + files, tmp.path());
  const ProcessResult on = runProcess(std::string(OBJREC_RECOGNIZE_EXE) + dds() + " --timeout-ms 20000 --csv " +
                                          q(tmp / "dds.csv") + files, tmp.path());
  ASSERT_EQ(off.exit_code, 0) << off.err;
  ASSERT_EQ(on.exit_code, 0) << on.err;
  // The same CSV (objrec-eval's columns) but for the latency column.
  const auto a = csvRows(readFile(tmp / "offline.csv")), b = csvRows(readFile(tmp / "dds.csv"));
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 9u);
  EXPECT_EQ(b.front(), (std::vector<std::string>{"id", "object", "tx", "ty", "tz", "qx", "qy", "qz", "qw", "fitness",
                                                 "score", "latency_ms"}));
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), 12u);
    ASSERT_EQ(b[i].size(), 12u);
    for (std::size_t k = 0; k + 1 < 12; ++k) EXPECT_EQ(a[i][k], b[i][k]) << "row " << i << " column " << k;
  }
  // One JSON document per file, in order, with the same "id" and "clusters" as offline.
  const auto ja = lines(off.out), jb = lines(on.out);
  ASSERT_EQ(ja.size(), jb.size());
  for (std::size_t i = 0; i < ja.size(); ++i) {
    auto x = nlohmann::json::parse(ja[i]), y = nlohmann::json::parse(jb[i]);
    EXPECT_EQ(x["id"], y["id"]);
    // Stage timings differ run to run; everything else is the same.
    for (auto* doc : {&x, &y})
      for (auto& c : (*doc)["clusters"]) c.erase("timings");
    EXPECT_EQ(x["clusters"], y["clusters"]) << x["id"];
    EXPECT_TRUE(y.contains("latency_ms"));
    EXPECT_TRUE(y["status"] == "OK" || y["status"] == "NO_MATCH") << y["status"];
  }
}

TEST_F(DdsCli, RecognizeWithoutAServiceFailsWithAClearMessage) {
  const Query q0 = readQueries(dataset).front();
  const ProcessResult r = runProcess(std::string(OBJREC_RECOGNIZE_EXE) + " --domain " + std::to_string(kNoServiceDomain) +
                                         " --interface lo --timeout-ms 800 " + q(q0.file), tmp.path());
  EXPECT_EQ(r.exit_code, 7) << r.err;
  EXPECT_NE(r.err.find("no objrec-service found on domain " + std::to_string(kNoServiceDomain)), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(DdsCli, RecognizeReportsARefusedFilePerFile) {
  const Query q0 = readQueries(dataset).front();
  {
    std::ofstream nan(tmp / "nan.ply");
    nan << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
        << "nan nan nan\nnan nan nan\nnan nan nan\n";
  }
  const ProcessResult r = runProcess(std::string(OBJREC_RECOGNIZE_EXE) + dds() + " --timeout-ms 20000 " +
                                         q(tmp / "nan.ply") + " " + q(q0.file), tmp.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const auto docs = lines(r.out);
  ASSERT_EQ(docs.size(), 2u) << r.out;
  const auto bad = nlohmann::json::parse(docs[0]), good = nlohmann::json::parse(docs[1]);
  EXPECT_EQ(bad["id"], "nan");
  EXPECT_EQ(bad["code"], 2);
  EXPECT_NE(bad["error"].get<std::string>().find("finite"), std::string::npos) << bad;
  EXPECT_EQ(good["status"], "OK");
}

TEST_F(DdsCli, EnrollTalksToTheRunningService) {
  auto r = enroll("list --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto list = nlohmann::json::parse(r.out);
  ASSERT_EQ(list.size(), 3u) << r.out;

  r = enroll("remove hammer view_00");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("removed view hammer/view_00"), std::string::npos) << r.out;
  r = enroll("show hammer --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).size(), 3u) << r.out;

  r = enroll("remove hammer");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = enroll("list --json");
  list = nlohmann::json::parse(r.out);
  ASSERT_EQ(list.size(), 2u) << r.out;
  r = enroll("show hammer");
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;

  r = enroll("add --object hammer --view v0 " + q(dataset + "/models/hammer/view_00.pcd"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("stored view hammer/v0"), std::string::npos) << r.out;
  r = enroll("show hammer --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).size(), 1u) << r.out;

  // The dataset folder is read by the service: the path is the service host's (the same machine here).
  r = enroll("import --json --dataset " + q(dataset));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["files"], 12);
  EXPECT_EQ(report["imported"], 4);  // hammer's views, removed above
  EXPECT_EQ(report["failed"], 0);
  r = enroll("show hammer --json");
  EXPECT_EQ(nlohmann::json::parse(r.out).size(), 5u) << r.out;

  r = enroll("remove no_such_object");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("no_such_object"), std::string::npos) << r.err;
  r = enroll("import --dataset " + q(tmp / "missing"));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  r = enroll("check");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("database file only"), std::string::npos) << r.err;
}

// Issue 11 section 2: a primitive enrolled into the service's file with --db is published (the service polls the
// file's catalogue version, 2 s) as an object without views; recognition goes on; over DDS it can be removed but
// not added, and no view may be added under its name.
TEST_F(DdsCli, APrimitiveAddedToTheServicesFileIsPublishedAndCanBeRemoved) {
  const std::string db = q(tmp / "models.db");
  ProcessResult r = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + db + " add-primitive --object pipe --cylinder 0.05,1.2",
                               tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json pipe;
  for (int i = 0; i < 40 && pipe.is_null(); ++i) {
    r = enroll("list --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const auto& o : nlohmann::json::parse(r.out))
      if (o["object"] == "pipe") pipe = o;
    if (pipe.is_null()) std::this_thread::sleep_for(250ms);
  }
  ASSERT_FALSE(pipe.is_null()) << "the service never published the primitive: " << r.out;
  EXPECT_EQ(pipe["views"], 0);

  const Query q0 = readQueries(dataset).front();
  r = runProcess(std::string(OBJREC_RECOGNIZE_EXE) + dds() + " --timeout-ms 20000 " + q(q0.file), tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto status = nlohmann::json::parse(lines(r.out).at(0))["status"];
  EXPECT_TRUE(status == "OK" || status == "NO_MATCH") << r.out;

  r = enroll("add-primitive --object valve --cylinder 0.05");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("database file only"), std::string::npos) << r.err;
  r = enroll("add --object pipe --view v0 " + q(dataset + "/models/hammer/view_00.pcd"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("object 'pipe' is a primitive"), std::string::npos) << r.err;
  r = enroll("remove pipe");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + db + " --json list", tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& o : nlohmann::json::parse(r.out)) EXPECT_NE(o["object"], "pipe");
}

// objrec-enroll's acts go through one interface (objrec/catalogue.hpp) with a file and a service behind it: the
// same acts on a copy of the service's file (--db) and on the service (--service) print the same JSON, key for
// key and in the same order, and the same text -- apart from the keys only the file knows (README, "One interface,
// two targets"), which the file prints and the service leaves out, and import's wall time.
TEST_F(DdsCli, EnrollPrintsTheSameForTheSameActOnAFileAndOnTheService) {
  const std::string copy = tmp / "offline.db";  // the service's file before any change: the same catalogue
  fs::copy_file(tmp / "models.db", copy);
  if (fs::exists(tmp / "models.db-wal")) fs::copy_file(tmp / "models.db-wal", copy + "-wal");
  const auto local = [&](const std::string& args) {
    return runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(copy) + " " + args, tmp.path());
  };
  using ojson = nlohmann::ordered_json;
  // Runs `args` both ways; both must succeed and, without `file_only` on the file's side and without `timings` on
  // either, print the same JSON.
  const auto sameJson = [&](const std::string& args, const std::vector<std::string>& file_only,
                            const std::vector<std::string>& timings = {}) {
    const ProcessResult a = local(args + " --json"), b = enroll(args + " --json");
    ASSERT_EQ(a.exit_code, 0) << args << ": " << a.err;
    ASSERT_EQ(b.exit_code, 0) << args << ": " << b.err;
    ojson ja = ojson::parse(a.out), jb = ojson::parse(b.out);
    const auto strip = [&](ojson& doc, bool expect_present) {
      const auto one = [&](ojson& o) {
        for (const auto& k : file_only) {
          EXPECT_EQ(o.contains(k), expect_present) << args << ": key " << k << " in " << o.dump();
          o.erase(k);
        }
      };
      if (doc.is_array()) for (auto& o : doc) one(o);
      else one(doc);
    };
    strip(ja, true);
    strip(jb, false);
    for (const auto& k : timings) {
      EXPECT_TRUE(ja.contains(k) && jb.contains(k)) << args << ": " << k;
      ja.erase(k);
      jb.erase(k);
    }
    EXPECT_EQ(ja, jb) << args << "\nfile:    " << a.out << "service: " << b.out;
  };
  const auto sameText = [&](const std::string& args) {
    const ProcessResult a = local(args), b = enroll(args);
    ASSERT_EQ(a.exit_code, 0) << args << ": " << a.err;
    ASSERT_EQ(b.exit_code, 0) << args << ": " << b.err;
    EXPECT_EQ(a.out, b.out) << args;
  };
  const std::vector<std::string> view_file_only = {"has_normals", "voxel_size", "viewpoint", "source", "descriptors"};
  const std::string frame = q(dataset + "/models/hammer/view_00.pcd");

  sameJson("list", {});
  sameText("list");
  sameJson("show hammer", view_file_only);
  sameJson("show hammer view_01", view_file_only);
  sameJson("add --object hammer --view extra " + frame, {});
  sameJson("add --object hammer --view extra --replace " + frame, {});
  sameText("add --object hammer --view extra2 " + frame);
  sameJson("remove hammer extra", {});
  sameText("remove hammer extra2");
  sameJson("show hammer", view_file_only);
  sameJson("remove mug", {"removed_views", "primitive"});
  // A removal's version reaches a new client in the service's status (once a second): wait for it, as documented.
  {
    Client c(clientOptions(domain));
    ASSERT_TRUE(c.waitForService(10s));
    const auto want = ModelDatabase::open(copy, OpenMode::ReadOnly).catalogueVersion();
    std::uint64_t seen = 0;
    for (int i = 0; i < 40 && seen < want; ++i) {
      if (const auto s = c.status(1500ms)) seen = s->catalogue_version;
      if (seen < want) std::this_thread::sleep_for(100ms);
    }
    ASSERT_EQ(seen, want) << "the service's status never showed the removal's catalogue version";
  }
  sameJson("list", {});
  sameText("list");
  sameJson("import --dataset " + q(dataset), {"replaced", "stopped"}, {"seconds"});  // mug's views come back

  // A refused act fails alike: the same exit code, and both messages name what is missing.
  for (const std::string args : {"show no_such_object", "show hammer no_such_view", "remove hammer no_such_view"}) {
    const ProcessResult a = local(args), b = enroll(args);
    EXPECT_EQ(a.exit_code, 3) << args << ": " << a.err;
    EXPECT_EQ(b.exit_code, a.exit_code) << args << ": " << b.err;
    const std::string missing = args.substr(args.rfind(' ') + 1);
    EXPECT_NE(a.err.find(missing), std::string::npos) << a.err;
    EXPECT_NE(b.err.find(missing), std::string::npos) << b.err;
  }
}

TEST_F(DdsCli, EnrollWithoutAServiceFailsWithAClearMessage) {
  const ProcessResult r = runProcess(std::string(OBJREC_ENROLL_EXE) + " --service --domain " + std::to_string(kNoServiceDomain) +
                                         " --interface lo --timeout-ms 800 list", tmp.path());
  EXPECT_EQ(r.exit_code, 7) << r.err;
  EXPECT_NE(r.err.find("no objrec-service found"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace objrec::itest
