// IMAGE requests over DDS against the offline path (opt-in, not run by ctest; figures in README "Underwater
// images", "Over DDS and ROS 2"):
//   objrec-bench-image-dds [FRAMES_DIR] [ROUNDS] [DOMAIN]
// Starts the real objrec-service on DOMAIN (default 230) on loopback with a database holding one cylinder
// primitive, then for every .jpg of FRAMES_DIR (default ../shared/data/underwater/trashcan, every video folder;
// masks skipped) ROUNDS times (default 1): the library call objrec-recognize --image makes in its own process
// (enhancement + ROI_shape + the mono poses, timed here), then the same image as an IMAGE request with
// objrec::Client::recognizeImage (round trip). Prints the percentiles of both, the service's own time and the
// difference, which is what DDS adds (the image there and the answer back).
#include "../support/bench_service.hpp"  // the service process and its client; percentile

#include "objrec/underwater/image_recognition.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

using namespace objrec;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : std::string(OBJREC_SHARED_DATA) + "/underwater/trashcan";
  const int rounds = argc > 2 ? std::max(1, std::atoi(argv[2])) : 1;
  const int domain = argc > 3 ? std::atoi(argv[3]) : 230;
  std::vector<std::string> frames;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".jpg") frames.push_back(e.path().string());
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) {
    std::fprintf(stderr, "no .jpg under %s\n", dir.c_str());
    return 1;
  }
  itest::TempDir tmp("bench-image-dds");
  {
    auto db = ModelDatabase::open(tmp / "models.db", OpenMode::ReadWrite, true);
    db.addPrimitive("pipe", Primitive::cylinder(0.05));
  }
  itest::ServiceOptions o;
  o.db = tmp / "models.db";
  o.domain = domain;
  o.workers = 1;
  o.log = tmp / "service.log";
  bench::BenchService running(o);
  if (!running.ready()) return 1;
  Client& client = running.client;
  const std::vector<NamedPrimitive> prims = {{"pipe", Primitive::cylinder(0.05)}};
  std::vector<double> offline, rt, sv, diff;
  int same = 0, n = 0;
  cv::Size size;
  for (int round = 0; round < rounds; ++round)
    for (const std::string& f : frames) {
      const cv::Mat img = cv::imread(f, cv::IMREAD_COLOR);
      if (img.empty()) continue;
      size = img.size();
      Eigen::Matrix3d K;
      K << 400, 0, 0.5 * (img.cols - 1), 0, 400, 0.5 * (img.rows - 1), 0, 0, 1;
      stereo::CameraInfo cam;
      cam.width = std::uint32_t(img.cols);
      cam.height = std::uint32_t(img.rows);
      cam.distortion_model = "plumb_bob";
      cam.D = {0, 0, 0, 0, 0};
      cam.K = {400, 0, 0.5 * (img.cols - 1), 0, 400, 0.5 * (img.rows - 1), 0, 0, 1};
      cam.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      cam.P = {400, 0, 0.5 * (img.cols - 1), 0, 0, 400, 0.5 * (img.rows - 1), 0, 0, 0, 1, 0};
      const auto t0 = std::chrono::steady_clock::now();
      const underwater::ImageRecognition local =
          underwater::recognizeImage(img, underwater::UnderwaterParams{}, underwater::DetectorKind::Shape, cv::Mat(), prims, K);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      stereo::Image image;
      image.mat = img;
      image.encoding = stereo::Encoding::Bgr8;
      const ImageReply r = client.recognizeImage(image, cam, {}, std::chrono::seconds(30));
      if (!r.ok()) {
        std::fprintf(stderr, "%s: %s: %s\n", f.c_str(), toString(r.status), r.message.c_str());
        continue;
      }
      ++n;
      bool eq = r.output.detections.size() == local.detections.size();
      for (std::size_t i = 0; eq && i < local.detections.size(); ++i)
        eq = r.output.detections[i].box == local.detections[i].box && r.output.detections[i].score == local.detections[i].score &&
             r.output.detections[i].mask_rle == local.detections[i].mask_rle;
      same += eq;
      offline.push_back(ms);
      rt.push_back(r.round_trip_ms);
      sv.push_back(r.service_ms);
      diff.push_back(r.round_trip_ms - ms);
    }
  std::printf("%d frames (%dx%d, %s), one IMAGE request at a time, 1 worker, loopback [ms]\n", n, size.width, size.height,
              dir.c_str());
  std::printf("%-34s %8s %8s %8s\n", "", "p50", "p90", "max");
  auto row = [&](const char* name, const std::vector<double>& v) {
    std::printf("%-34s %8.1f %8.1f %8.1f\n", name, bench::percentile(v, 0.5), bench::percentile(v, 0.9),
                bench::percentile(v, 1.0));
  };
  row("offline (library call, in process)", offline);
  row("DDS round trip (recognizeImage)", rt);
  row("  of which in the service", sv);
  row("round trip - offline", diff);
  std::printf("same detections, boxes, scores and masks as offline: %d of %d frames\n", same, n);
  return same == n ? 0 : 1;
}
