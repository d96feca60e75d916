// Reading a dataset folder: queries.csv, query files, model views, dataset.json, and clear errors.
#include "objrec/eval/dataset.hpp"

#include "eval_test_util.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace objrec::eval {
namespace {

namespace fs = std::filesystem;
const char* const kHeader = "id,object,tx,ty,tz,qx,qy,qz,qw\n";

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

/// Expects `f` to throw objrec::Error with `code` and a message containing every one of `parts`.
template <typename F>
void expectError(F f, ErrorCode code, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << "\n  lacks: " << p;
  }
}

/// A small valid dataset: two objects (box: two views, can: one), three queries (one a scene).
struct Folder {
  test::TempDir dir{"dataset"};
  Folder() {
    const auto root = dir.path();
    fs::create_directories(root / "models" / "box");
    fs::create_directories(root / "models" / "can");
    saveCloud((root / "models/box/front.pcd").string(), test::boxSurface(0.04, 0.04, 0.08, 0.01));
    saveCloud((root / "models/box/back.ply").string(), test::boxSurface(0.04, 0.04, 0.08, 0.01, 3));
    saveCloud((root / "models/can/v0.pcd").string(), test::cylinderSurface(0.03, 0.1, 0.01));
    write(root / "models/box/notes.txt", "ignored");
    fs::create_directories(root / "queries");
    for (const char* id : {"q1", "q2", "scene"}) saveCloud((root / "queries" / (std::string(id) + ".pcd")).string(), test::boxSurface(0.04, 0.04, 0.08, 0.01));
    write(root / "queries.csv", std::string("id,object,tx,ty,tz,qx,qy,qz,qw,note\n") +
                                    "q1,box,0.1,0.2,0.8,0,0,0,1,first\n"
                                    "q2,unknown,,,,,,,,\n"
                                    "scene,box,0,0,1,0,0,0.7071068,0.7071068,\n"
                                    "\n"
                                    "scene,can,0.2,0,1,0,0,0,1,\n");
    write(root / "meta.csv", "anything\n");
  }
  fs::path root() const { return dir.path(); }
};

TEST(eval_csv, SplitsQuotedFields) {
  EXPECT_EQ(splitCsvLine("a,\"b,c\",,\"d\"\"e\""), (std::vector<std::string>{"a", "b,c", "", "d\"e"}));
  EXPECT_EQ(splitCsvLine("x,y\r"), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(splitCsvLine(""), std::vector<std::string>{""});
}

TEST(eval_queries_csv, ParsesPosesEmptyPosesScenesAndExtraColumns) {
  const auto q = parseQueriesCsv(std::string("\xEF\xBB\xBF") + "id,object,tx,ty,tz,qx,qy,qz,qw,extra\r\n"
                                     "a,box,1,2,3,0,0,0,1.0e0,x\r\n"
                                     "b,unknown,,,,,,,,\r\n"
                                     "a,can,+0.5,0,0,0,0,1,0,y\r\n",
                                 "queries.csv");
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].id, "a");
  ASSERT_EQ(q[0].truth.size(), 2u);  // rows of one id need not be consecutive
  EXPECT_EQ(q[0].truth[0].object, "box");
  EXPECT_EQ(q[0].truth[0].line, 2);
  EXPECT_EQ(q[0].truth[1].object, "can");
  EXPECT_EQ(q[0].truth[1].line, 4);
  ASSERT_TRUE(q[0].truth[1].pose.has_value());
  EXPECT_DOUBLE_EQ(q[0].truth[1].pose->t.x(), 0.5);
  EXPECT_DOUBLE_EQ(q[0].truth[1].pose->q.z(), 1.0);
  EXPECT_FALSE(q[1].truth[0].pose.has_value());
  EXPECT_EQ(q[1].truth[0].object, "unknown");
}

TEST(eval_queries_csv, ErrorsNameTheFileAndLine) {
  auto parse = [](const std::string& body) { return [body] { parseQueriesCsv(body, "data/queries.csv"); }; };
  expectError(parse("object,id,tx,ty,tz,qx,qy,qz,qw\n"), ErrorCode::InvalidInput, {"data/queries.csv:1", "in this order"});
  expectError(parse("id,object,tx,ty,tz\n"), ErrorCode::InvalidInput, {"data/queries.csv:1"});
  expectError(parse(""), ErrorCode::InvalidInput, {"empty file"});
  expectError(parse(std::string(kHeader) + "a,box,0,0,0,0,0,0,1\nb,box,1,2\n"), ErrorCode::InvalidInput,
              {"data/queries.csv:3", "at least 9 fields", "got 4"});
  expectError(parse(std::string(kHeader) + "a,box,0,0,,0,0,0,1\n"), ErrorCode::InvalidInput, {":2", "partial"});
  expectError(parse(std::string(kHeader) + "a,box,0,zero,0,0,0,0,1\n"), ErrorCode::InvalidInput,
              {":2", "column ty", "'zero'"});
  expectError(parse(std::string(kHeader) + "a,box,0,0,0,0,0,0,0\n"), ErrorCode::InvalidInput, {":2", "zero"});
  expectError(parse(std::string(kHeader) + "a,box,0,0,0,0,0,0,2\n"), ErrorCode::InvalidInput, {":2", "unit quaternion"});
  expectError(parse(std::string(kHeader) + ",box,,,,,,,\n"), ErrorCode::InvalidInput, {":2", "empty id"});
  expectError(parse(std::string(kHeader) + "../x,box,,,,,,,\n"), ErrorCode::InvalidInput, {":2", "not a file name"});
  expectError(parse(std::string(kHeader) + "a,,,,,,,,\n"), ErrorCode::InvalidInput, {":2", "empty object"});
  expectError(parse(std::string(kHeader) + "a,box,nan,0,0,0,0,0,1\n"), ErrorCode::InvalidInput, {"finite"});
}

TEST(eval_dataset, LoadsAValidFolder) {
  Folder f;
  write(f.root() / "dataset.json", R"({"crop_box": [-0.5, -0.5, 0.2, 0.5, 0.5, 1.5], "generator": {"seed": 3}})");
  const Dataset ds = loadDataset(f.root().string());
  EXPECT_EQ(ds.objectNames(), (std::vector<std::string>{"box", "can"}));
  ASSERT_EQ(ds.models.at("box").size(), 2u);
  EXPECT_EQ(ds.models.at("box")[0].view, "back");  // sorted by view name; notes.txt ignored
  EXPECT_EQ(ds.models.at("box")[1].view, "front");
  ASSERT_EQ(ds.queries.size(), 3u);
  EXPECT_EQ(ds.instanceCount(), 4u);
  EXPECT_EQ(ds.queries[2].id, "scene");
  EXPECT_EQ(ds.queries[2].truth.size(), 2u);
  EXPECT_EQ(fs::path(ds.queries[0].cloud_path).filename(), "q1.pcd");
  ASSERT_TRUE(ds.crop_box.has_value());
  EXPECT_FLOAT_EQ(ds.crop_box->min.z(), 0.2f);
  EXPECT_FLOAT_EQ(ds.crop_box->max.z(), 1.5f);
  EXPECT_EQ(ds.hints["generator"]["seed"], 3);  // other keys kept
  const Points3f box = loadModelPoints(ds, "box");
  EXPECT_EQ(box.size(), test::boxSurface(0.04, 0.04, 0.08, 0.01).size() * 2);
  expectError([&] { loadModelPoints(ds, "nothing"); }, ErrorCode::NotFound, {"nothing"});
}

TEST(eval_dataset, MissingQueryFileNamesTheIdLineAndPaths) {
  Folder f;
  fs::remove(f.root() / "queries/q2.pcd");
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::NotFound,
              {"queries.csv:3", "'q2'", "q2.pcd", "q2.ply"});
}

TEST(eval_dataset, UnknownObjectNameIsAnError) {
  Folder f;
  write(f.root() / "queries.csv", std::string(kHeader) + "q1,boxx,,,,,,,\n");
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"queries.csv:2", "'boxx'", "unknown"});
  DatasetOptions lax;
  lax.require_models = false;
  EXPECT_NO_THROW(loadDataset(f.root().string(), lax));
}

TEST(eval_dataset, AmbiguousQueryFileIsAnError) {
  Folder f;
  saveCloud((f.root() / "queries/q1.ply").string(), test::boxSurface(0.04, 0.04, 0.08, 0.02));
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"'q1'", "both"});
}

TEST(eval_dataset, MissingPiecesAreNotFound) {
  expectError([] { loadDataset("/nonexistent/objrec/dataset"); }, ErrorCode::NotFound, {"does not exist"});
  {
    Folder f;
    fs::remove(f.root() / "queries.csv");
    expectError([&] { loadDataset(f.root().string()); }, ErrorCode::NotFound, {"queries.csv"});
  }
  {
    Folder f;
    fs::remove_all(f.root() / "models");
    expectError([&] { loadDataset(f.root().string()); }, ErrorCode::NotFound, {"models/"});
  }
  {
    Folder f;
    write(f.root() / "queries.csv", kHeader);
    expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"no query rows"});
  }
}

TEST(eval_dataset, MalformedDatasetJsonIsAnError) {
  Folder f;
  write(f.root() / "dataset.json", "{\"crop_box\": [1, 2, 3]}");
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"dataset.json", "crop_box", "six numbers"});
  write(f.root() / "dataset.json", "{\"crop_box\": [1, 1, 1, 0, 0, 0]}");
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"min above its max"});
  write(f.root() / "dataset.json", "{not json");
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"dataset.json", "not valid JSON"});
  write(f.root() / "dataset.json", "[1, 2]");
  expectError([&] { loadDataset(f.root().string()); }, ErrorCode::InvalidInput, {"JSON object"});
}

}  // namespace
}  // namespace objrec::eval
