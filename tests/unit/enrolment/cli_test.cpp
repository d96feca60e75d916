// Process-level tests of objrec-enroll and objrec-recognize: the built executables are run with std::system on
// real files, and their exit codes, stdout and stderr are checked -- the good paths and every bad-input path
// (missing or corrupt database, missing / text / all-NaN cloud files, unknown object, bad option strings).
#include "enrolment_test_support.hpp"

#include "objrec/error.hpp"
#include "objrec/model_db.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <map>
#include <string>

namespace objrec {
namespace {

using test::q;
using test::TempDir;
namespace fs = std::filesystem;

const std::string kEnroll = OBJREC_ENROLL_EXE;
const std::string kRecognize = OBJREC_RECOGNIZE_EXE;

const int kInvalid = exitCodeFor(ErrorCode::InvalidInput);
const int kNotFound = exitCodeFor(ErrorCode::NotFound);
const int kDatabase = exitCodeFor(ErrorCode::Database);
const int kIo = exitCodeFor(ErrorCode::Io);
const int kConfig = exitCodeFor(ErrorCode::Config);

test::ProcessResult enroll(const TempDir& tmp, const std::string& args) { return test::runProcess(q(kEnroll) + " " + args, tmp.path()); }
test::ProcessResult recognize(const TempDir& tmp, const std::string& args) {
  return test::runProcess(q(kRecognize) + " " + args, tmp.path());
}

// A dataset of two objects with two views each and a few isolated queries, imported with the CLI.
struct Enrolled {
  explicit Enrolled(const TempDir& tmp, int queries = 0) {
    data = test::makeDataset(test::smallSpec({"mug", "hammer"}, 2, 1, queries), tmp / "data");
    db = tmp / "models.db";
    const auto r = enroll(tmp, "--db " + q(db) + " import --dataset " + q(data) + " --jobs 2");
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  std::string data, db;
};

// ---- objrec-enroll -----------------------------------------------------------------------------------------

TEST(EnrollCli, ImportListShowExportRemoveReindexCheck) {
  TempDir tmp("enroll");
  const std::string data = test::makeDataset(test::smallSpec({"mug", "hammer"}, 2), tmp / "data");
  const std::string db = tmp / "models.db";

  auto r = enroll(tmp, "--db " + q(db) + " --json import --dataset " + q(data) + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["imported"], 4);
  EXPECT_EQ(j["failed"], 0);
  EXPECT_NE(r.err.find("[4/4]"), std::string::npos) << r.err;  // progress on stderr
  EXPECT_NE(r.err.find("views/s"), std::string::npos) << r.err;

  // Import again: skipped. Global options may also follow the command.
  r = enroll(tmp, "import --dataset " + q(data) + " --db " + q(db));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("skipped 4"), std::string::npos) << r.out;

  r = enroll(tmp, "--db " + q(db) + " list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("hammer"), std::string::npos);
  EXPECT_NE(r.out.find("mug"), std::string::npos);
  r = enroll(tmp, "--db " + q(db) + " --json list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["object"], "hammer");
  EXPECT_EQ(j[0]["views"], 2);

  r = enroll(tmp, "--db " + q(db) + " show mug");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("view_01"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(db) + " --json show mug view_01");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["view"], "view_01");
  EXPECT_GT(j["points"].get<int>(), 100);
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " show teapot").exit_code, kNotFound);
  r = enroll(tmp, "--db " + q(db) + " show mug nope");
  EXPECT_EQ(r.exit_code, kNotFound);
  EXPECT_NE(r.err.find("view_00"), std::string::npos) << r.err;  // names the views that exist

  r = enroll(tmp, "--db " + q(db) + " export mug view_00 " + q(tmp / "mug.ply"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "mug.ply"));
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " export mug view_00 " + q(tmp / "mug.txt")).exit_code, kInvalid);
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " export mug nope " + q(tmp / "x.pcd")).exit_code, kNotFound);

  // add: frames from files (here the exported view), then --replace.
  r = enroll(tmp, "--db " + q(db) + " --json add --object mug --view extra --viewpoint 0,0,1 " + q(tmp / "mug.ply"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["view_id"].get<int>(), 0);
  EXPECT_EQ(j["frames"], 1);
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " add --object mug --view extra " + q(tmp / "mug.ply")).exit_code, kInvalid);
  r = enroll(tmp, "--db " + q(db) + " add --object mug --view extra --replace " + q(tmp / "mug.ply") + " " + q(tmp / "mug.ply"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("replaced"), std::string::npos) << r.out;
  // --register: the exported view lies in the object frame already, so registration finds ~ the identity.
  r = enroll(tmp, "--db " + q(db) + " --json add --register --object mug --view registered " + q(tmp / "mug.ply"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["registration"]["performed"].get<bool>());
  EXPECT_GT(j["registration"]["fitness"].get<double>(), 0.9);

  r = enroll(tmp, "--db " + q(db) + " remove mug extra");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " show mug extra").exit_code, kNotFound);
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " remove mug extra").exit_code, kNotFound);
  r = enroll(tmp, "--db " + q(db) + " remove hammer");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(enroll(tmp, "--db " + q(db) + " show hammer").exit_code, kNotFound);

  r = enroll(tmp, "--db " + q(db) + " reindex");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("re-described 3 view(s), 0 changed"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(db) + " check");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ok"), std::string::npos) << r.out;

  // A config with other radii: check warns, reindex fixes it.
  test::writeFile(tmp.path() / "radii.yaml", "recognition:\n  features:\n    fpfh_radii: [0.02, 0.03]\n");
  r = enroll(tmp, "--db " + q(db) + " --config " + q(tmp / "radii.yaml") + " --json check");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["warnings"].size(), 3u);
  r = enroll(tmp, "--db " + q(db) + " --config " + q(tmp / "radii.yaml") + " reindex --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 changed"), std::string::npos) << r.out;

  r = enroll(tmp, "print-config");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("recognition:"), std::string::npos);
  EXPECT_NE(r.out.find("enrolment:"), std::string::npos);
  r = enroll(tmp, "--config " + q(tmp / "radii.yaml") + " print-config");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0.03"), std::string::npos);
}

// `objrec-enroll --db FILE --dataset DIR`, the form scripts outside the project use, is import.
TEST(EnrollCli, TheShortFormDbDatasetImports) {
  TempDir tmp("enroll-short");
  const std::string data = test::makeDataset(test::smallSpec({"mug", "hammer"}, 2), tmp / "data");
  const std::string db = tmp / "models.db";
  auto r = enroll(tmp, "--db " + q(db) + " --dataset " + q(data) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["imported"], 4);
  EXPECT_EQ(j["failed"], 0);
  r = enroll(tmp, "--db " + q(db) + " --dataset " + q(data));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("skipped 4"), std::string::npos) << r.out;
  // Neither a command nor --dataset: a usage error that names both.
  r = enroll(tmp, "--db " + q(db));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--dataset DIR"), std::string::npos) << r.err;
  // Both: ambiguous, refused.
  r = enroll(tmp, "--db " + q(db) + " --dataset " + q(data) + " list");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(EnrollCli, BadInputsFailWithTheirExitCodesAndCreateNothing) {
  TempDir tmp("enroll-bad");
  const std::string missing = tmp / "missing.db";
  for (const std::string cmd : {"list", "show mug", "remove mug", "export mug v out.pcd", "reindex", "check"}) {
    const auto r = enroll(tmp, "--db " + q(missing) + " " + cmd);
    EXPECT_EQ(r.exit_code, kNotFound) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("does not exist"), std::string::npos) << cmd << ": " << r.err;
    EXPECT_FALSE(fs::exists(missing)) << cmd << " created the database";
  }

  // No --db at all.
  EXPECT_EQ(enroll(tmp, "list").exit_code, kInvalid);

  // A file that is not a database.
  test::writeFile(tmp.path() / "corrupt.db", std::string(4096, 'x'));
  for (const std::string cmd : {"list", "reindex"}) {
    const auto r = enroll(tmp, "--db " + q(tmp / "corrupt.db") + " " + cmd);
    EXPECT_EQ(r.exit_code, kDatabase) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("corrupt.db"), std::string::npos) << cmd << ": " << r.err;
  }

  // add: missing, text and all-NaN frame files; none of them creates the database.
  const std::string fresh = tmp / "fresh.db";
  test::writeFile(tmp.path() / "text.pcd", "not a cloud\n");
  test::writeNanPly(tmp.path() / "nan.ply", 300);
  auto r = enroll(tmp, "--db " + q(fresh) + " add --object a --view b " + q(tmp / "none.pcd"));
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;
  EXPECT_NE(r.err.find("none.pcd"), std::string::npos) << r.err;
  r = enroll(tmp, "--db " + q(fresh) + " add --object a --view b " + q(tmp / "text.pcd"));
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  EXPECT_NE(r.err.find("text.pcd"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(fresh));
  r = enroll(tmp, "--db " + q(fresh) + " add --object a --view b " + q(tmp / "nan.ply"));
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  EXPECT_NE(r.err.find("no finite points"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(fresh));  // created for the view, removed again when the view was refused
  EXPECT_EQ(enroll(tmp, "--db " + q(fresh) + " add --object a --view b --viewpoint 1,2 " + q(tmp / "nan.ply")).exit_code, kInvalid);
  EXPECT_EQ(enroll(tmp, "--db " + q(fresh) + " add --view b " + q(tmp / "nan.ply")).exit_code, kInvalid);  // no --object

  // import: a folder that is not a dataset does not create the database either.
  r = enroll(tmp, "--db " + q(fresh) + " import --dataset " + q(tmp / "no_such_dir"));
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;
  r = enroll(tmp, "--db " + q(fresh) + " import --dataset " + q(tmp.path().string()));
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;
  EXPECT_FALSE(fs::exists(fresh));
  // ... nor does a dataset whose every file fails.
  fs::create_directories(tmp.path() / "allbad" / "models" / "x");
  test::writeFile(tmp.path() / "allbad" / "models" / "x" / "v.pcd", "");
  r = enroll(tmp, "--db " + q(fresh) + " import --dataset " + q(tmp / "allbad"));
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  EXPECT_FALSE(fs::exists(fresh));

  // import with bad files: the good ones are stored, each bad one is named, the exit code is the first's.
  const std::string data = test::makeDataset(test::smallSpec({"mug"}, 1), tmp / "data");
  fs::create_directories(fs::path(data) / "models" / "broken");
  test::writeFile(fs::path(data) / "models" / "broken" / "v.pcd", "garbage");
  r = enroll(tmp, "--db " + q(fresh) + " --json import --dataset " + q(data));
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["imported"], 1);
  ASSERT_EQ(j["errors"].size(), 1u);
  EXPECT_NE(j["errors"][0]["file"].get<std::string>().find("broken/v.pcd"), std::string::npos);
  EXPECT_NE(r.err.find("broken/v.pcd"), std::string::npos) << r.err;

  // Bad config file, unknown command and option.
  test::writeFile(tmp.path() / "bad.yaml", "recognition:\n  no_such_key: 1\n");
  r = enroll(tmp, "--db " + q(fresh) + " --config " + q(tmp / "bad.yaml") + " list");
  EXPECT_EQ(r.exit_code, kConfig) << r.err;
  EXPECT_NE(r.err.find("no_such_key"), std::string::npos) << r.err;
  EXPECT_EQ(enroll(tmp, "--db " + q(fresh) + " --config " + q(tmp / "none.yaml") + " list").exit_code, kNotFound);
  EXPECT_EQ(enroll(tmp, "--db " + q(fresh) + " list --bogus").exit_code, kInvalid);
  EXPECT_EQ(enroll(tmp, "").exit_code, kInvalid);  // no command
  EXPECT_EQ(enroll(tmp, "--help").exit_code, 0);
}

// ---- objrec-recognize --------------------------------------------------------------------------------------

TEST(RecognizeCli, PrintsOneJsonDocumentPerFileAndTheCsv) {
  TempDir tmp("recognize");
  const Enrolled e(tmp, 3);
  std::string files;
  std::vector<std::string> ids;
  for (const auto& row : test::readCsv(fs::path(e.data) / "queries.csv")) {
    if (row[0] == "id") continue;
    files += " " + q(e.data + "/queries/" + row[0] + ".pcd");
    ids.push_back(row[0]);
  }
  ASSERT_EQ(ids.size(), 3u);
  const std::string csv = tmp / "out.csv";
  const auto r = recognize(tmp, "--db " + q(e.db) + " --threads 2 --csv " + q(csv) + files);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto docs = test::lines(r.out);
  ASSERT_EQ(docs.size(), 3u) << r.out;
  int recognised = 0;
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const auto j = nlohmann::ordered_json::parse(docs[i]);
    EXPECT_EQ(j["id"], ids[i]);
    ASSERT_TRUE(j.contains("clusters")) << docs[i];
    EXPECT_EQ(j.begin().key(), "file");  // stable key order
    EXPECT_GT(j["input_points"].get<int>(), 0);
    ASSERT_FALSE(j["clusters"].empty());
    const auto& c = j["clusters"][0];
    EXPECT_EQ(c["pose"]["q"].size(), 4u);
    EXPECT_TRUE(c.contains("timings"));
    EXPECT_TRUE(c["timings"].contains("ransac_ms"));
    if (c["valid"].get<bool>()) ++recognised;
  }
  EXPECT_GE(recognised, 1);

  const auto rows = test::readCsv(csv);
  ASSERT_GE(rows.size(), 4u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"id", "object", "tx", "ty", "tz", "qx", "qy", "qz", "qw", "fitness",
                                                "score", "latency_ms"}));
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 12u);
    if (rows[i][1] == "unknown") EXPECT_EQ(rows[i][2], "");
    else EXPECT_NE(rows[i][2], "");
  }
  EXPECT_FALSE(fs::exists(csv + ".tmp"));

  // Per-request options are accepted.
  const auto opts = recognize(tmp, "--db " + q(e.db) + " --objects mug,hammer --threshold 0.3 --remove-plane "
                                   "--crop=-1,-1,0,1,1,3 --world-transform 0,0,0,0,0,0,1 " + q(e.data + "/queries/" + ids[0] + ".pcd"));
  EXPECT_EQ(opts.exit_code, 0) << opts.err;
  EXPECT_EQ(test::lines(opts.out).size(), 1u);
}

TEST(RecognizeCli, BadFilesAreReportedPerFileAndTheRunGoesOn) {
  TempDir tmp("recognize-bad");
  const Enrolled e(tmp, 1);
  std::string good;
  for (const auto& row : test::readCsv(fs::path(e.data) / "queries.csv"))
    if (row[0] != "id") good = e.data + "/queries/" + row[0] + ".pcd";
  test::writeFile(tmp.path() / "text.pcd", "just some text\nand more\n");
  test::writeNanPly(tmp.path() / "nan.ply", 200);
  const std::string csv = tmp / "p.csv";
  const auto r = recognize(tmp, "--db " + q(e.db) + " --csv " + q(csv) + " " + q(tmp / "missing.pcd") + " " + q(tmp / "text.pcd") +
                                    " " + q(tmp / "nan.ply") + " " + q(good));
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;  // the first failure's code
  const auto docs = test::lines(r.out);
  ASSERT_EQ(docs.size(), 4u) << r.out;
  const int expected[] = {kNotFound, kInvalid, kInvalid};
  for (int i = 0; i < 3; ++i) {
    const auto j = nlohmann::json::parse(docs[std::size_t(i)]);
    EXPECT_EQ(j["code"], expected[i]) << docs[std::size_t(i)];
    EXPECT_TRUE(j.contains("file"));
    EXPECT_FALSE(j["error"].get<std::string>().empty());
  }
  EXPECT_TRUE(nlohmann::json::parse(docs[3]).contains("clusters")) << docs[3];
  EXPECT_NE(r.err.find("missing.pcd"), std::string::npos) << r.err;
  const auto rows = test::readCsv(csv);
  ASSERT_EQ(rows.size(), 5u);  // header + one row per file
  EXPECT_EQ(rows[1][0], "missing");
  EXPECT_EQ(rows[1][1], "unknown");
}

TEST(RecognizeCli, RunLevelErrorsStopBeforeAnyFile) {
  TempDir tmp("recognize-run");
  const Enrolled e(tmp);
  const std::string cloud = tmp / "c.ply";
  test::writeNanPly(cloud, 10);

  // Missing database: refused, not created.
  auto r = recognize(tmp, "--db " + q(tmp / "none.db") + " " + q(cloud));
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "none.db"));
  EXPECT_TRUE(r.out.empty());
  // Corrupt database.
  test::writeFile(tmp.path() / "corrupt.db", "SQLite format 3" + std::string(5000, '\0'));
  r = recognize(tmp, "--db " + q(tmp / "corrupt.db") + " " + q(cloud));
  EXPECT_EQ(r.exit_code, kDatabase) << r.err;
  test::writeFile(tmp.path() / "text.db", "hello\n");
  EXPECT_EQ(recognize(tmp, "--db " + q(tmp / "text.db") + " " + q(cloud)).exit_code, kDatabase);
  // Unknown object in --objects: NotFound, naming the enrolled ones.
  r = recognize(tmp, "--db " + q(e.db) + " --objects mug,teapot " + q(cloud));
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;
  EXPECT_NE(r.err.find("teapot"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("hammer"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
  // Bad option strings.
  for (const std::string opt : {"--crop 1,2,3", "--crop 0,0,0,1,1,x", "--crop 1,1,1,0,0,0", "--world-transform 1,2,3",
                                "--world-transform 0,0,0,0,0,0,0", "--threshold 1.5", "--threshold abc", "--threads -1",
                                "--objects ,", "--bogus"}) {
    r = recognize(tmp, "--db " + q(e.db) + " " + opt + " " + q(cloud));
    EXPECT_EQ(r.exit_code, kInvalid) << opt << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << opt;
  }
  EXPECT_EQ(recognize(tmp, "--db " + q(e.db)).exit_code, kInvalid);  // no files
  // No --db: the DDS mode, which says that no service is there (on a domain no other test uses).
  r = recognize(tmp, "--domain 231 --timeout-ms 300 " + q(cloud));
  EXPECT_EQ(r.exit_code, objrec::exitCodeFor(objrec::ErrorCode::Timeout)) << r.err;
  EXPECT_NE(r.err.find("no objrec-service found on domain 231"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
  // A CSV path that cannot be written.
  EXPECT_EQ(recognize(tmp, "--db " + q(e.db) + " --csv " + q(tmp / "no/dir/x.csv") + " " + q(cloud)).exit_code, kIo);

  r = recognize(tmp, "--print-config");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("accept_threshold"), std::string::npos);
  r = recognize(tmp, "--threads 3 --print-config");
  EXPECT_NE(r.out.find("threads: 3"), std::string::npos) << r.out;
}


// ---- objrec-enroll add-primitive (issue 11 section 2) -----------------------------------------------------

// "N object(s), catalogue version V" of `list`: V.
std::uint64_t listedVersion(const TempDir& tmp, const std::string& db) {
  const auto r = enroll(tmp, "--db " + q(db) + " list");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto at = r.out.find("catalogue version ");
  if (at == std::string::npos) {
    ADD_FAILURE() << r.out;
    return 0;
  }
  return std::stoull(r.out.substr(at + 18));
}

}  // namespace

TEST(EnrollCli, PrimitivesAreAddedListedShownCheckedAndRemoved) {
  TempDir tmp("enroll-prim");
  const Enrolled e(tmp, 2);
  const std::uint64_t v0 = listedVersion(tmp, e.db);
  EXPECT_EQ(v0, 4u);

  auto r = enroll(tmp, "--db " + q(e.db) + " add-primitive --object pipe --cylinder 0.05,1.2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("stored primitive pipe"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cylinder, radius 0.05 m, length 1.2 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("catalogue version 5"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(e.db) + " --json add-primitive --object crate --box 0.4,0.3,0.2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["primitive"]["shape"], "box");
  EXPECT_EQ(j["primitive"]["sides"], nlohmann::json::array({0.4, 0.3, 0.2}));
  EXPECT_EQ(j["catalogue_version"], 6);
  EXPECT_EQ(j["replaced"], false);
  r = enroll(tmp, "add-primitive --object hose --cylinder 0.02 --db " + q(e.db) + " --json");  // options after the command
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["primitive"]["length"].is_null());

  r = enroll(tmp, "--db " + q(e.db) + " list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("SHAPE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cylinder:r=0.05,l=1.2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cylinder:r=0.02\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("box:0.4x0.3x0.2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("5 object(s), catalogue version 7"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(e.db) + " --json list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 5u);
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& o : j) by_name[o["object"].get<std::string>()] = o;
  EXPECT_EQ(by_name["pipe"]["views"], 0);
  EXPECT_EQ(by_name["pipe"]["primitive"]["shape"], "cylinder");
  EXPECT_EQ(by_name["pipe"]["primitive"]["radius"], 0.05);
  EXPECT_EQ(by_name["pipe"]["primitive"]["length"], 1.2);
  EXPECT_TRUE(by_name["mug"]["primitive"].is_null());
  EXPECT_EQ(by_name["mug"]["views"], 2);  // the existing fields are unchanged

  r = enroll(tmp, "--db " + q(e.db) + " show pipe");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("object pipe: primitive cylinder, radius 0.05 m, length 1.2 m, no views"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(e.db) + " --json show crate");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["primitive"]["shape"], "box");
  r = enroll(tmp, "--db " + q(e.db) + " show pipe front");
  EXPECT_EQ(r.exit_code, kNotFound) << r.err;
  EXPECT_NE(r.err.find("is a primitive"), std::string::npos) << r.err;

  // check: sound, and no "has no views" warning for a primitive.
  r = enroll(tmp, "--db " + q(e.db) + " --json check");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["ok"].get<bool>());
  for (const auto& w : j["warnings"]) EXPECT_EQ(w.get<std::string>().find("pipe"), std::string::npos) << w;

  // The recogniser on a database with primitives: they have no views and are not matched; the rest works.
  std::string files;
  for (const auto& row : test::readCsv(fs::path(e.data) / "queries.csv"))
    if (row[0] != "id") files += " " + q(e.data + "/queries/" + row[0] + ".pcd");
  r = recognize(tmp, "--db " + q(e.db) + files);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto docs = test::lines(r.out);
  ASSERT_EQ(docs.size(), 2u) << r.out;
  for (const auto& d : docs) {
    const auto doc = nlohmann::json::parse(d);
    ASSERT_TRUE(doc.contains("clusters")) << d;
    for (const auto& c : doc["clusters"]) {
      const std::string object = c["object"].get<std::string>();
      EXPECT_TRUE(object == "mug" || object == "hammer" || object == "unknown") << object;
    }
  }

  // --replace changes the shape, remove removes the primitive; each a catalogue change.
  r = enroll(tmp, "--db " + q(e.db) + " add-primitive --object pipe --cylinder 0.06 --replace");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("replaced primitive pipe"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("catalogue version 8"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(e.db) + " remove pipe");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("removed primitive pipe (cylinder, radius 0.06 m, length not given)"), std::string::npos) << r.out;
  EXPECT_EQ(listedVersion(tmp, e.db), 9u);
  EXPECT_EQ(enroll(tmp, "--db " + q(e.db) + " show pipe").exit_code, kNotFound);
  EXPECT_EQ(enroll(tmp, "--db " + q(e.db) + " remove pipe").exit_code, kNotFound);
}

TEST(EnrollCli, BadPrimitivesAreRefusedByNameAndChangeNothing) {
  TempDir tmp("enroll-prim-bad");
  const Enrolled e(tmp, 0);
  ASSERT_EQ(enroll(tmp, "--db " + q(e.db) + " add-primitive --object pipe --cylinder 0.05").exit_code, 0);
  const std::uint64_t v0 = listedVersion(tmp, e.db);
  const std::string add = "--db " + q(e.db) + " add-primitive --object ";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"valve --cylinder -0.05", "the cylinder's radius must be > 0 m (got -0.05)"},
      {"valve --cylinder=-0.05", "radius must be > 0"},
      {"valve --cylinder 0", "radius must be > 0"},
      {"valve --cylinder", "--cylinder"},  // the value is missing
      {"valve --cylinder abc", "'abc' is not a finite number"},
      {"valve --cylinder 0.05,1,2", "expected RADIUS or RADIUS,LENGTH"},
      {"valve --cylinder 0.05,0", "the length must be > 0 m"},
      {"valve --cylinder 0.05,-1", "the length must be > 0 m"},
      {"valve --box 0.4,0.3", "expected 3 comma-separated numbers, got 2"},
      {"valve --box 0.4,-0.3,0.2", "box side 2 must be > 0 m (got -0.3)"},
      {"valve", "add-primitive needs --cylinder RADIUS[,LENGTH] or --box A,B,C"},
      {"valve --cylinder 0.05 --box 1,1,1", "excludes"},
      {"mug --cylinder 0.04", "object 'mug' already exists with 2 views and is not a primitive"},
      {"mug --cylinder 0.04 --replace", "object 'mug' already exists with 2 views"},
      {"pipe --cylinder 0.06", "primitive 'pipe' already exists (cylinder, radius 0.05 m, length not given)"},
  };
  for (const auto& c : cases) {
    const auto r = enroll(tmp, add + c.args);
    EXPECT_EQ(r.exit_code, kInvalid) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
  }
  auto r = enroll(tmp, "--db " + q(e.db) + " add-primitive --cylinder 0.05");  // no --object
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  EXPECT_NE(r.err.find("--object is required"), std::string::npos) << r.err;
  // A view under a primitive's name.
  ASSERT_EQ(enroll(tmp, "--db " + q(e.db) + " export mug view_00 " + q(tmp / "mug.ply")).exit_code, 0);
  r = enroll(tmp, "--db " + q(e.db) + " add --object pipe --view front " + q(tmp / "mug.ply"));
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  EXPECT_NE(r.err.find("object 'pipe' is a primitive"), std::string::npos) << r.err;
  EXPECT_EQ(listedVersion(tmp, e.db), v0);
  // Over DDS there is no primitive enrolment (the IDL's enrolment request is @final): refused before connecting.
  r = enroll(tmp, "--service --domain 231 --timeout-ms 300 add-primitive --object valve --cylinder 0.05");
  EXPECT_EQ(r.exit_code, kInvalid) << r.err;
  EXPECT_NE(r.err.find("add-primitive works on a database file only"), std::string::npos) << r.err;
  // A refused first primitive leaves no new database behind; a good one creates it.
  const std::string fresh = tmp / "fresh.db";
  EXPECT_EQ(enroll(tmp, "--db " + q(fresh) + " add-primitive --object valve --cylinder -1").exit_code, kInvalid);
  EXPECT_FALSE(fs::exists(fresh));
  ASSERT_EQ(enroll(tmp, "--db " + q(fresh) + " add-primitive --object valve --box 0.1,0.2,0.3").exit_code, 0);
  EXPECT_EQ(listedVersion(tmp, fresh), 1u);
}

// A database written by the build before primitives (schema 2, ../model_db/data/schema_v2.db): read as it is,
// migrated by the first change, checked sound.
TEST(EnrollCli, ASchema2DatabaseIsReadAsItIsAndMigratedByAddPrimitive) {
  TempDir tmp("enroll-prim-migrate");
  const std::string db = tmp / "v2.db";
  fs::copy_file(std::string(OBJREC_MODEL_DB_TEST_DATA) + "/schema_v2.db", db);
  auto r = enroll(tmp, "--db " + q(db) + " list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 object(s), catalogue version 3"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(db) + " add-primitive --object pipe --cylinder 0.045,3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("catalogue version 4"), std::string::npos) << r.out;
  r = enroll(tmp, "--db " + q(db) + " check");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = enroll(tmp, "--db " + q(db) + " --json list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 3u);
  EXPECT_EQ(j[0]["object"], "ball");
  EXPECT_EQ(j[0]["views"], 2);
  EXPECT_EQ(j[2]["object"], "pipe");
  EXPECT_EQ(j[2]["primitive"]["radius"], 0.045);
}

}  // namespace objrec
