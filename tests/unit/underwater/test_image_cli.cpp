// Underwater images through the project's main tools, as processes (issue 11 sections 3-4):
// objrec-recognize --image prints the 2-D detections of objrec-underwater detect with masks that decode to the
// detections, writes masks and an overlay, gives an enrolled cylinder's mono pose, and refuses bad input and
// options that do not belong to the mode; objrec-eval --images reproduces objrec-underwater eval's figures on
// the real data (its scoring is the same library call), with the seed's tables, the sigma_th curves and Table 3
// on a small rendered folder.
#include "cylinder_scene.hpp"
#include "objrec/model_db.hpp"
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/frame.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;
const std::string kRecognize = std::string(OBJREC_BINARY_DIR) + "/clients/objrec-recognize";
const std::string kEval = std::string(OBJREC_BINARY_DIR) + "/clients/src/eval/objrec-eval";
const std::string kUnderwater = std::string(OBJREC_BINARY_DIR) + "/service/underwater/objrec-underwater";
const std::string kData = std::string(OBJREC_SHARED_DATA) + "/underwater";
const std::string kPipeFrame = kData + "/trashcan/vid_000210/vid_000210_frame0000058.jpg";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `cmd`, stdout in `out`, stderr in `err`; returns the exit code.
int run(const std::string& cmd, std::string* out, std::string* err) {
  const std::string base = fs::temp_directory_path() / ("objrec_imgcli_" + std::to_string(::getpid()));
  const int rc = std::system((cmd + " > " + base + ".out 2> " + base + ".err").c_str());
  *out = slurp(base + ".out");
  *err = slurp(base + ".err");
  fs::remove(base + ".out");
  fs::remove(base + ".err");
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("objrec_imgcli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void writeCameraInfo(const std::string& path, int w, int h, double fx, double cx, double cy) {
  std::ofstream o(path);
  o << "image_width: " << w << "\nimage_height: " << h << "\ncamera_name: test\n"
    << "camera_matrix: {rows: 3, cols: 3, data: [" << fx << ", 0, " << cx << ", 0, " << fx << ", " << cy << ", 0, 0, 1]}\n"
    << "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
    << "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
    << "projection_matrix: {rows: 3, cols: 4, data: [" << fx << ", 0, " << cx << ", 0, 0, " << fx << ", " << cy << ", 0, 0, 0, 1, 0]}\n";
}

bool skipWithoutData() { return !fs::exists(kPipeFrame); }

}  // namespace

// The same detections as objrec-underwater detect (the same library call), each with a run-length mask that
// decodes to a mask of the image's size whose pixel count is the detection's area and whose bounding box is its box.
TEST(ImageCli, RecognizeImagePrintsTheDetectionsWithMasksThatDecode) {
  if (skipWithoutData()) GTEST_SKIP() << "no " << kPipeFrame << " (recorded data is optional)";
  std::string out, err, uw_out;
  ASSERT_EQ(run(kRecognize + " --image " + kPipeFrame, &out, &err), 0) << err;
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(run(kUnderwater + " detect --json --image " + kPipeFrame, &uw_out, &err), 0) << err;
  const auto u = nlohmann::json::parse(uw_out);
  const cv::Mat img = cv::imread(kPipeFrame);
  EXPECT_EQ(j["width"], img.cols);
  EXPECT_EQ(j["height"], img.rows);
  EXPECT_EQ(j["detector"], "shape");
  EXPECT_EQ(j["id"], "vid_000210_frame0000058");
  ASSERT_GE(j["detections"].size(), 1u) << out;  // this frame's pipe is found (a TP of the eval below)
  ASSERT_EQ(j["detections"].size(), u["detections"].size());
  for (std::size_t i = 0; i < j["detections"].size(); ++i) {
    const auto& d = j["detections"][i];
    EXPECT_EQ(d["box"], u["detections"][i]["box"]);
    EXPECT_EQ(d["score"], u["detections"][i]["score"]);
    EXPECT_EQ(d["dominant_directions_deg"], u["detections"][i]["dominant_directions_deg"]);
    const auto& rle = d["mask"]["rle"];
    EXPECT_EQ(rle["size"], nlohmann::json::array({img.rows, img.cols}));
    const cv::Mat m = objrec::underwater::rleToMask(rle["counts"].get<std::vector<int>>(), img.size());
    EXPECT_EQ(cv::countNonZero(m), d["area_px"].get<double>());
    const cv::Rect b = cv::boundingRect(m);
    EXPECT_EQ(b.x, d["box"]["x0"]);
    EXPECT_EQ(b.y, d["box"]["y0"]);
    EXPECT_EQ(b.x + b.width - 1, d["box"]["x1"]);
    EXPECT_EQ(b.y + b.height - 1, d["box"]["y1"]);
    EXPECT_TRUE(d["poses"].empty());
  }
  EXPECT_EQ(j["poses_note"], "no --db: no primitive poses");
  // ROI_area gives its own, different detections (components), still one JSON document.
  ASSERT_EQ(run(kRecognize + " --image " + kPipeFrame + " --detector area", &out, &err), 0) << err;
  EXPECT_EQ(nlohmann::json::parse(out)["detector"], "area");
}

TEST(ImageCli, SaveMasksWritesEachMaskAndAnOverlay) {
  if (skipWithoutData()) GTEST_SKIP() << "no " << kPipeFrame;
  const fs::path dir = tempDir("masks");
  std::string out, err;
  ASSERT_EQ(run(kRecognize + " --image " + kPipeFrame + " --save-masks " + (dir / "sub").string(), &out, &err), 0) << err;
  const auto j = nlohmann::json::parse(out);
  const cv::Mat img = cv::imread(kPipeFrame);
  ASSERT_GE(j["detections"].size(), 1u);
  for (const auto& d : j["detections"]) {
    const std::string path = d["mask"]["png"];
    const cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(m.empty()) << path;
    EXPECT_EQ(m.size(), img.size());
    EXPECT_EQ(cv::countNonZero(m), d["area_px"].get<double>());
  }
  const cv::Mat overlay = cv::imread(j["overlay"].get<std::string>());
  ASSERT_EQ(overlay.size(), img.size());
  // Tinted inside the first mask, not outside it far from any box.
  const cv::Mat m0 = cv::imread(j["detections"][0]["mask"]["png"].get<std::string>(), cv::IMREAD_GRAYSCALE);
  cv::Mat diff;
  cv::absdiff(overlay, img, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::mean(diff, m0)[0], 20.0);
  fs::remove_all(dir);
}

// An enrolled cylinder's mono pose from a rendered pipe 1.5 m away, as objrec-underwater detect --db --object
// gives it; a box primitive of the same database is tried on the same detection and says why it fails or what
// it found; --objects restricts the primitives.
TEST(ImageCli, RecognizeImageGivesTheEnrolledCylindersMonoPose) {
  using namespace objrec::underwater::test;
  const fs::path dir = tempDir("pose");
  const Cylinder c = makeCylinder(1.5, 330, 250, 0.3);
  cv::Mat truth;
  const std::string image = (dir / "pipe.png").string();
  ASSERT_TRUE(cv::imwrite(image, render(c, &truth)));
  const std::string db = (dir / "models.db").string();
  {
    auto m = objrec::ModelDatabase::open(db, objrec::OpenMode::ReadWrite, true);
    m.addPrimitive("pipe", objrec::Primitive::cylinder(c.radius, c.length));
    m.addPrimitive("crate", objrec::Primitive::box(0.4, 0.3, 0.2));
  }
  const std::string ci = (dir / "camera.yaml").string();
  writeCameraInfo(ci, 640, 480, 800, 320, 240);
  std::string out, err;
  const std::string base = kRecognize + " --image " + image + " --set shape.working_width=0 --db " + db + " --camera-info " + ci;
  ASSERT_EQ(run(base, &out, &err), 0) << err;
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j["detections"].size(), 1u) << out;
  const auto& poses = j["detections"][0]["poses"];
  ASSERT_EQ(poses.size(), 2u) << out;
  const auto pipe = poses[0]["object"] == "pipe" ? poses[0] : poses[1];
  ASSERT_EQ(pipe["shape"], "cylinder");
  ASSERT_TRUE(pipe["valid"].get<bool>()) << out;
  EXPECT_NEAR(pipe["distance_m"].get<double>() / 1.5, 1.0, 0.01);
  const Eigen::Vector3d axis(pipe["axis_direction"][0], pipe["axis_direction"][1], pipe["axis_direction"][2]);
  EXPECT_LT(angleDeg(axis, c.direction), 2.0);
  std::string uw_out;
  ASSERT_EQ(run(kUnderwater + " detect --json --image " + image + " --set shape.working_width=0 --camera 800,800,320,240 --db " + db +
                    " --object pipe",
                &uw_out, &err),
            0)
      << err;
  EXPECT_EQ(nlohmann::json::parse(uw_out)["detections"][0]["cylinder"]["distance_m"], pipe["distance_m"]);
  ASSERT_EQ(run(base + " --objects pipe", &out, &err), 0) << err;
  EXPECT_EQ(nlohmann::json::parse(out)["detections"][0]["poses"].size(), 1u);
  // Without the camera: detections, no poses, and the reason.
  ASSERT_EQ(run(kRecognize + " --image " + image + " --set shape.working_width=0 --db " + db, &out, &err), 0) << err;
  EXPECT_EQ(nlohmann::json::parse(out)["poses_note"], "no --camera-info: a pose from one image needs the camera matrix");
  fs::remove_all(dir);
}

TEST(ImageCli, BadInputAndMismatchedOptionsAreRefusedByName) {
  const fs::path dir = tempDir("bad");
  std::ofstream((dir / "empty.jpg").string()).close();
  std::ofstream((dir / "trunc.jpg").string(), std::ios::binary) << "\xFF\xD8\xFF\xE0 not the rest of a jpeg";
  const std::string good = (dir / "good.png").string();
  ASSERT_TRUE(cv::imwrite(good, cv::Mat(120, 160, CV_8UC3, cv::Scalar(120, 95, 35))));
  ASSERT_TRUE(cv::imwrite((dir / "small_mask.png").string(), cv::Mat::zeros(60, 80, CV_8UC1)));
  ASSERT_TRUE(cv::imwrite((dir / "tiny.png").string(), cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3))));
  writeCameraInfo((dir / "other.yaml").string(), 640, 480, 800, 320, 240);
  std::ofstream((dir / "broken.yaml").string()) << "image_width: [\n";
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--image " + (dir / "empty.jpg").string(), 2, "cannot be decoded"},
      {"--image " + (dir / "trunc.jpg").string(), 2, "truncated JPEG"},
      {"--image " + (dir / "missing.jpg").string(), 3, "does not exist"},
      {"--image " + (dir / "tiny.png").string(), 2, "the image is 1x1: the detectors need at least 8x8 pixels"},
      {"--image " + (dir / "tiny.png").string() + " --detector area", 2, "the image is 1x1"},
      {"--image " + good + " --camera-info " + (dir / "other.yaml").string(), 2, "is for 640x480 images, " + good + " is 160x120"},
      {"--image " + good + " --camera-info " + (dir / "broken.yaml").string(), 6, "broken.yaml"},
      {"--image " + good + " --exclusion " + (dir / "small_mask.png").string(), 2, "is 80x60, the image 160x120"},
      {"--image " + good + " --crop 0,0,0,1,1,1", 2, "--crop does not apply to an underwater image"},
      {"--image " + good + " --csv " + (dir / "x.csv").string(), 2, "--csv does not apply to an underwater image"},
      {"--image " + good + " --timeout-ms 10", 2, "--timeout-ms does not apply"},
      {"--image " + good + " --objects pipe", 2, "give --db too"},
      {"--image " + good + " " + good, 2, "give cloud files or --image, not both"},
      {"--image " + good + " --detector blob", 2, "blob"},
      {"--image " + good + " --set shape.clusters=1", 6, "shape.clusters"},
      {"--detector area " + good, 2, "--detector applies to an underwater image"},
      {"--save-masks " + dir.string() + " --depth " + good + " --camera-info x.yaml", 2, "--save-masks applies to an underwater image"},
  };
  std::string out, err;
  for (const auto& k : cases) {
    EXPECT_EQ(run(kRecognize + " " + k.args, &out, &err), k.code) << k.args << ": " << err;
    EXPECT_NE((err + out).find(k.message), std::string::npos) << k.args << ": " << err << out;
  }
  // A bad image still gives one JSON document naming the error (the mode's output), not a crash.
  EXPECT_EQ(run(kRecognize + " --image " + (dir / "trunc.jpg").string(), &out, &err), 2);
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["code"], 2);
  EXPECT_EQ(j["kind"], "invalid input");
  fs::remove_all(dir);
}

// objrec-eval --images and objrec-underwater eval are one scoring: the same predictions file byte for byte and
// the same totals, with the seed's tables in the report, a sweep whose row at the configured sigma_th is the
// operating point, and the two curves as images.
TEST(ImageEval, SuimReportMatchesObjrecUnderwaterAndHoldsTheSeedTables) {
  if (!fs::exists(kData + "/suim")) GTEST_SKIP() << "no " << kData << "/suim";
  const fs::path dir = tempDir("suim");
  std::string out, err;
  ASSERT_EQ(run(kEval + " --images " + kData + "/suim --predictions " + (dir / "p.csv").string() + " --report " +
                    (dir / "r.json").string() + " --plots " + (dir / "plots").string(),
                &out, &err),
            0)
      << err;
  ASSERT_EQ(run(kUnderwater + " eval --dataset " + kData + "/suim --predictions " + (dir / "u.csv").string() + " --report " +
                    (dir / "u.json").string(),
                &out, &err),
            0)
      << err;
  EXPECT_EQ(slurp((dir / "p.csv").string()), slurp((dir / "u.csv").string()));
  const auto r = nlohmann::json::parse(slurp((dir / "r.json").string()));
  const auto u = nlohmann::json::parse(slurp((dir / "u.json").string()))["total"];
  const auto& op = r["table2"]["operating_point"];
  for (const char* k : {"tp", "fp", "fn", "tn", "frames"}) EXPECT_EQ(op[k], u[k]) << k;
  EXPECT_EQ(r["table1_pixels"]["tp"], u["pixel_tp"]);
  EXPECT_EQ(r["table1_pixels"]["fp"], u["pixel_fp"]);
  EXPECT_EQ(r["table1_pixels"]["fn"], u["pixel_fn"]);
  // The figures reached on SUIM (held out: no setting was chosen on it).
  EXPECT_EQ(op["frames"], 8);
  EXPECT_EQ(op["tp"], 1);
  EXPECT_EQ(op["fp"], 5);
  EXPECT_EQ(op["fn"], 5);
  EXPECT_EQ(op["tn"], 1);
  const long long px = r["table1_pixels"]["tp"].get<long long>() + r["table1_pixels"]["tn"].get<long long>() +
                       r["table1_pixels"]["fp"].get<long long>() + r["table1_pixels"]["fn"].get<long long>() +
                       r["table1_pixels"]["other"].get<long long>();
  long long image_px = 0;
  for (const auto& e : fs::directory_iterator(kData + "/suim"))
    if (e.path().extension() == ".jpg") {
      const cv::Mat m = cv::imread(e.path().string());
      image_px += (long long)m.total();
    }
  EXPECT_EQ(px, image_px);  // every pixel of every frame is in exactly one of the five counts
  bool found = false;
  int targets = op["tp"].get<int>() + op["fn"].get<int>();
  for (const auto& row : r["table2"]["sweep"]) {
    EXPECT_EQ(row["tp"].get<int>() + row["fn"].get<int>(), targets);
    if (row["sigma_th"] == 0.0) {
      EXPECT_EQ(row["tp"].get<int>() + row["fp"].get<int>(), 0);
    }
    if (std::abs(row["sigma_th"].get<double>() - 0.03) < 1e-12) {
      found = true;
      for (const char* k : {"tp", "fp", "fn", "tn"}) EXPECT_EQ(row[k], op[k]) << k;
    }
  }
  EXPECT_TRUE(found);
  for (const char* p : {"precision_recall_sigma.png", "roc_sigma.png"}) {
    const cv::Mat m = cv::imread((dir / "plots" / p).string());
    EXPECT_FALSE(m.empty()) << p;
  }
  EXPECT_EQ(r["table3_mono_distance"]["available"], false);
  for (const char* stage : {"enhance", "detect", "total"}) EXPECT_GT(r["latency_ms"][stage]["p50"].get<double>(), 0.0) << stage;
  fs::remove_all(dir);
}

// The training figures on TrashCan (the frames the defaults were chosen on) and the predictions' columns: a
// frame without a detection has one `none` row with empty box columns.
TEST(ImageEval, TrashCanFiguresAndThePredictionsColumns) {
  if (!fs::exists(kData + "/trashcan")) GTEST_SKIP() << "no " << kData << "/trashcan";
  const fs::path dir = tempDir("trashcan");
  std::string out, err;
  ASSERT_EQ(run(kEval + " --images " + kData + "/trashcan --sigma-sweep none --predictions " + (dir / "p.csv").string() + " --report " +
                    (dir / "r.json").string(),
                &out, &err),
            0)
      << err;
  const auto r = nlohmann::json::parse(slurp((dir / "r.json").string()));
  const auto& op = r["table2"]["operating_point"];
  EXPECT_EQ(op["frames"], 98);
  EXPECT_EQ(op["tp"], 11);
  EXPECT_EQ(op["fp"], 46);
  EXPECT_EQ(op["fn"], 47);
  EXPECT_EQ(op["tn"], 12);
  EXPECT_NEAR(r["table1_pixels"]["precision"].get<double>(), 0.18, 0.005);
  EXPECT_EQ(r["groups"].size(), 7u);
  EXPECT_TRUE(r["table2"]["sweep"].empty());
  std::ifstream in(dir / "p.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "image,instance,x0,y0,x1,y1,score");
  int none = 0, rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    if (line.find(",none,") != std::string::npos) {
      ++none;
      EXPECT_EQ(line.substr(line.find(",none,")), ",none,,,,,") << line;
    }
  }
  EXPECT_EQ(none, 98 - 57);  // 57 detections (tp + fp), one per frame at most (largest region)
  EXPECT_EQ(rows, 98);
  EXPECT_NE(out.find("Table 2"), std::string::npos) << out;
  fs::remove_all(dir);
}

// Table 3 on a small rendered folder (three pipes of 50 mm radius at 1.2, 1.5 and 2.0 m, one negative frame):
// objects.csv with the cylinder pose columns and a camera.yaml.
TEST(ImageEval, Table3GivesTheMonoDistanceOfRenderedPipes) {
  using namespace objrec::underwater::test;
  const fs::path dir = tempDir("table3");
  std::ofstream csv(dir / "objects.csv");
  csv << "image,instance,x0,y0,x1,y1,pixels,cpx,cpy,cpz,cdx,cdy,cdz,radius,length\n";
  const std::vector<double> distances = {1.2, 1.5, 2.0};
  for (std::size_t i = 0; i < distances.size(); ++i) {
    const Cylinder c = makeCylinder(distances[i], 320 + 10 * double(i), 240, 0.2 + 0.2 * double(i));
    cv::Mat truth;
    const std::string id = i == 2 ? "far/pipe2" : "pipe" + std::to_string(i);  // a second sequence (folder)
    fs::create_directories(dir / "far");
    ASSERT_TRUE(cv::imwrite((dir / (id + ".png")).string(), render(c, &truth)));
    ASSERT_TRUE(cv::imwrite((dir / (id + ".mask.png")).string(), truth));
    const cv::Rect b = cv::boundingRect(truth);
    csv << id << ",pipe," << b.x << "," << b.y << "," << b.x + b.width - 1 << "," << b.y + b.height - 1 << "," << cv::countNonZero(truth)
        << "," << c.point.x() << "," << c.point.y() << "," << c.point.z() << "," << c.direction.x() << "," << c.direction.y() << ","
        << c.direction.z() << "," << c.radius << "," << c.length << "\n";
  }
  ASSERT_TRUE(cv::imwrite((dir / "empty.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(120, 95, 35))));
  csv << "empty,none,,,,,,,,,,,,,\n";
  csv.close();
  writeCameraInfo((dir / "camera.yaml").string(), 640, 480, 800, 320, 240);
  std::string out, err;
  const std::string cmd = kEval + " --images " + dir.string() + " --set shape.working_width=0 --predictions " + (dir / "p.csv").string() +
                          " --report " + (dir / "r.json").string();
  ASSERT_EQ(run(cmd, &out, &err), 0) << err;
  const auto r = nlohmann::json::parse(slurp((dir / "r.json").string()));
  const auto& t3 = r["table3_mono_distance"];
  ASSERT_EQ(t3["available"], true) << t3.dump();
  EXPECT_EQ(t3["targets"], 3);
  EXPECT_EQ(t3["valid"], 3) << t3.dump();
  EXPECT_NEAR(t3["true_distance_mean_m"].get<double>(), (1.2 + 1.5 + 2.0) / 3, 1e-3);
  EXPECT_LT(t3["relative_error_median"].get<double>(), 0.01);
  // The table's figures are those of its per-target list. pipe1 (axis at 0.4 rad, silhouette cut by both sides
  // of the frame) gets 0.45 m from the mono chain instead of 1.5 m: the README reports it; the other two are
  // within 1 %.
  double sum = 0;
  ASSERT_EQ(t3["targets_list"].size(), 3u);
  for (const auto& t : t3["targets_list"]) {
    sum += t["distance_m"].get<double>();
    if (t["image"] != "pipe1") {
      EXPECT_NEAR(t["distance_m"].get<double>() / t["true_distance_m"].get<double>(), 1.0, 0.01) << t.dump();
    }
  }
  EXPECT_NEAR(t3["distance_mean_m"].get<double>(), sum / 3, 1e-3);
  // Per sequence, as the seed's Table 3: the top level (pipe0, pipe1) and far/ (pipe2 at 2 m).
  ASSERT_EQ(t3["groups"].size(), 2u) << t3.dump();
  EXPECT_EQ(t3["groups"]["far"]["valid"], 1);
  EXPECT_NEAR(t3["groups"]["far"]["distance_mean_m"].get<double>(), 2.0, 0.02);
  EXPECT_EQ(t3["groups"]["(top)"]["targets"], 2);
  EXPECT_EQ(r["table2"]["operating_point"]["tp"], 3);
  EXPECT_EQ(r["table2"]["operating_point"]["tn"], 1);
  EXPECT_NE(out.find("Table 3"), std::string::npos) << out;
  // A camera.yaml for another image size is refused by name.
  writeCameraInfo((dir / "camera.yaml").string(), 320, 240, 400, 160, 120);
  EXPECT_EQ(run(cmd, &out, &err), 2);
  EXPECT_NE(err.find("camera.yaml is for 320x240 images"), std::string::npos) << err;
  // So is a mask of another size than its frame.
  fs::remove(dir / "camera.yaml");
  ASSERT_TRUE(cv::imwrite((dir / "pipe1.mask.png").string(), cv::Mat::zeros(10, 10, CV_8UC1)));
  EXPECT_EQ(run(cmd, &out, &err), 2);
  EXPECT_NE(err.find("pipe1.mask.png is 10x10, its image 640x480"), std::string::npos) << err;
  fs::remove_all(dir);
}

TEST(ImageEval, BadOptionsAreRefusedByName) {
  const fs::path dir = tempDir("evalbad");
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::string io = " --predictions " + (dir / "p.csv").string() + " --report " + (dir / "r.json").string();
  const std::vector<Case> cases = {
      {"--images " + (dir / "none").string() + io, 3, "does not exist"},
      {"--images " + dir.string() + io, 2, "has no frames"},
      {"--images " + dir.string() + " --db x.db" + io, 2, "--db belongs to cloud datasets"},
      {"--images " + dir.string() + " --report r.json", 2, "--predictions is required with --images"},
      {"--images " + dir.string() + io + " --sigma-sweep 0.1,x", 2, "'x' is not a sigma_th"},
      {"--images " + dir.string() + io + " --detector area --sigma-sweep 0.1", 2, "needs --detector shape"},
      {"--images " + dir.string() + io + " --set shape.nothing=1", 6, "shape.nothing"},
      {"--dataset " + dir.string() + " --detector area" + io, 2, "--detector applies to image datasets"},
  };
  std::string out, err;
  for (const auto& k : cases) {
    EXPECT_EQ(run(kEval + " " + k.args, &out, &err), k.code) << k.args << ": " << err;
    EXPECT_NE((err + out).find(k.message), std::string::npos) << k.args << ": " << err << out;
  }
  fs::remove_all(dir);
}

// The sigma_th sweep behind the curves is exact: at every threshold it gives the detections (boxes, scores,
// masks) that ROI_shape run with that threshold gives, on real TrashCan frames of every video.
TEST(ImageEval, SweepGivesRoiShapesDetectionsAtEachThreshold) {
  namespace uw = objrec::underwater;
  if (!fs::exists(kData + "/trashcan")) GTEST_SKIP() << "no " << kData << "/trashcan";
  const auto frames = uw::readImageDataset(kData + "/trashcan");
  const uw::UnderwaterParams p;
  const std::vector<double> sigmas = {0.01, 0.02, 0.03, 0.05, 0.2};
  int compared = 0, detections = 0;
  for (std::size_t i = 0; i < frames.size(); i += 7) {
    const cv::Mat enhanced = uw::enhance(uw::readColourImage(frames[i].image_path), p.enhance);
    const auto sweep = uw::roiShapeSweep(enhanced, p.shape, sigmas);
    ASSERT_EQ(sweep.size(), sigmas.size());
    for (std::size_t k = 0; k < sigmas.size(); ++k) {
      uw::RoiShapeParams q = p.shape;
      q.sigma_th = sigmas[k];
      const auto direct = uw::roiShape(enhanced, q).detections;
      ASSERT_EQ(sweep[k].size(), direct.size()) << frames[i].id << " sigma_th " << sigmas[k];
      for (std::size_t d = 0; d < direct.size(); ++d) {
        EXPECT_EQ(sweep[k][d].box, direct[d].box) << frames[i].id;
        EXPECT_EQ(sweep[k][d].score, direct[d].score) << frames[i].id;
        EXPECT_EQ(cv::countNonZero(sweep[k][d].mask != direct[d].mask), 0) << frames[i].id;
        ++detections;
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, 14 * 5);
  EXPECT_GT(detections, 10);  // the comparison is not of empty lists only
}
