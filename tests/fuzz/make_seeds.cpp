// objrec-fuzz-seeds OUT: writes the seed corpus of every harness (OUT/<harness>/seed-*) with the project's own
// writers, so the seeds are what objrec itself produces: saveCloud (PCD, PLY), the DDS conversions + Cyclone's
// serialiser (PointCloud2, Image, CameraInfo, requests, enrolments), configToYaml / stereoParamsToYaml,
// cameraInfoToYaml, RecordingWriter. calib.txt and queries.csv have no writer in objrec (they come from
// Middlebury and from objrec-datagen's dataset writer): their seeds are the documented formats' examples.
// Deterministic: fixed clouds, fixed stamps. tests/fuzz/corpus/ holds its output plus the crashers found.
#include "cdr.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/recording.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <opencv2/core.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace {

namespace fs = std::filesystem;
using namespace objrec;

fs::path g_out;

fs::path folder(const std::string& harness) {
  const fs::path d = g_out / harness;
  fs::create_directories(d);
  return d;
}

void writeBytes(const std::string& harness, const std::string& name, const std::vector<std::uint8_t>& bytes,
                std::uint8_t prefix_byte = 0, bool prefix = false) {
  std::ofstream out(folder(harness) / name, std::ios::binary);
  if (prefix) out.put(char(prefix_byte));
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

void writeText(const std::string& harness, const std::string& name, const std::string& text) {
  std::ofstream(folder(harness) / name, std::ios::binary) << text;
}

// A small cloud: an organized 4 x 3 patch of a tilted plane, one invalid pixel, colour when asked.
PointCloud patch(bool colour) {
  PointCloud c;
  c.width = 4;
  c.height = 3;
  c.frame_id = "camera";
  for (std::uint32_t v = 0; v < c.height; ++v)
    for (std::uint32_t u = 0; u < c.width; ++u) {
      c.points.emplace_back(0.01f * u, 0.01f * v, 0.5f + 0.002f * u);
      if (colour) c.rgb.push_back({std::uint8_t(40 * u), std::uint8_t(60 * v), 200});
    }
  c.points[5].setConstant(std::numeric_limits<float>::quiet_NaN());
  return c;
}

stereo::CameraInfo camera(const std::string& name, double tx) {
  stereo::CameraInfo c;
  c.camera_name = name;
  c.frame_id = name + "_optical";
  c.width = 8;
  c.height = 6;
  c.D = {0, 0, 0, 0, 0};
  c.K = {10, 0, 4, 0, 10, 3, 0, 0, 1};
  c.P = {10, 0, 4, tx, 0, 10, 3, 0, 0, 0, 1, 0};
  return c;
}

stereo::Image image(int type, stereo::Encoding e, double value) {
  stereo::Image im;
  im.encoding = e;
  im.mat = cv::Mat(6, 8, type, cv::Scalar::all(value));
  return im;
}

dds::HeaderMsg header(dds::Arena& arena) {
  dds::HeaderMsg h{};
  h.stamp.sec = 1700000000;
  h.frame_id = arena.str("camera");
  return h;
}

void clouds() {
  saveCloud((folder("cloud_pcd") / "seed-xyz.pcd").string(), patch(false));
  saveCloud((folder("cloud_pcd") / "seed-xyzrgb.pcd").string(), patch(true));
  saveCloud((folder("cloud_pcd") / "seed-normals.pcd").string(), {{0, 0, 1}, {1, 0, 1}}, {{0, 0, -1}, {0, 0, -1}});
  saveCloud((folder("cloud_ply") / "seed-xyz.ply").string(), patch(false));
  saveCloud((folder("cloud_ply") / "seed-xyzrgb.ply").string(), patch(true));
  saveCloud((folder("cloud_ply") / "seed-normals.ply").string(), {{0, 0, 1}, {1, 0, 1}}, {{0, 0, -1}, {0, 0, -1}});
}

void ros2() {
  dds::Arena arena;
  for (bool colour : {false, true}) {
    const PointCloud2Buffer buf = toPointCloud2(patch(colour));
    dds::PointCloud2Msg msg{};
    dds::fillCloud(msg, buf, header(arena), arena);
    writeBytes("ros2_msgs", colour ? "seed-cloud-rgb" : "seed-cloud",
               fuzz::serialize(sensor_msgs_msg_dds__PointCloud2__desc, &msg), 0, true);
  }
  const stereo::Image ims[] = {image(CV_8UC1, stereo::Encoding::Mono8, 100), image(CV_16UC1, stereo::Encoding::Depth16U, 800),
                               image(CV_8UC3, stereo::Encoding::Bgr8, 50)};
  int i = 0;
  for (const stereo::Image& im : ims) {
    dds::ImageMsg msg{};
    dds::fillImage(msg, im, header(arena), arena);
    writeBytes("ros2_msgs", "seed-image-" + std::to_string(i++), fuzz::serialize(sensor_msgs_msg_dds__Image__desc, &msg), 1, true);
  }
  dds::CameraInfoMsg info{};
  dds::fillCameraInfo(info, camera("left", 0), header(arena), arena);
  writeBytes("ros2_msgs", "seed-camera-info", fuzz::serialize(sensor_msgs_msg_dds__CameraInfo__desc, &info), 2, true);
}

void requests() {
  dds::Arena arena;
  const PointCloud2Buffer buf = toPointCloud2(patch(true));
  {
    dds::RecognitionRequestMsg req{};
    req.request_id = arena.str("r1");
    req.client_id = arena.str("fuzz");
    req.header = header(arena);
    req.input_kind = objrec_msg_dds__InputKind_Constants_POINT_CLOUD;
    dds::fillCloud(req.cloud, buf, req.header, arena);
    RequestOptions o;
    o.candidate_objects = {"mug"};
    dds::fillOptions(req.options, o, 200, arena);
    writeBytes("dds_request", "seed-cloud", fuzz::serialize(objrec_msg_dds__RecognitionRequest__desc, &req));
  }
  // lying = a stereo pair of 8 x 6 images whose camera_infos claim 100000 x 100000: the service built
  // rectification maps of that size (40 GB) before comparing (regression input, see ImageInput::toCloudImpl).
  for (const int variant : {0, 1, 2}) {
    const bool stereo_pair = variant > 0, lying = variant == 2;
    dds::RecognitionRequestMsg req{};
    req.request_id = arena.str("r" + std::to_string(2 + variant));
    req.client_id = arena.str("fuzz");
    req.header = header(arena);
    req.input_kind = stereo_pair ? objrec_msg_dds__InputKind_Constants_STEREO : objrec_msg_dds__InputKind_Constants_DEPTH;
    const std::size_t n = stereo_pair ? 2 : 1;
    auto* images = arena.array<dds::ImageMsg>(n);
    auto* infos = arena.array<dds::CameraInfoMsg>(n);
    std::vector<stereo::Image> pixels;  // fillImage borrows the pixels: alive until serialised
    for (std::size_t k = 0; k < n; ++k) {
      pixels.push_back(stereo_pair ? image(CV_8UC1, stereo::Encoding::Mono8, 90 + 10 * k)
                                   : image(CV_16UC1, stereo::Encoding::Depth16U, 800));
    }
    for (std::size_t k = 0; k < n; ++k) {
      dds::fillImage(images[k], pixels[k], req.header, arena);
      stereo::CameraInfo info = camera(k ? "right" : "left", k ? -1.0 : 0.0);
      if (lying) info.width = info.height = 100000;
      dds::fillCameraInfo(infos[k], info, req.header, arena);
    }
    dds::setSequence(req.images, images, n);
    dds::setSequence(req.camera_infos, infos, n);
    dds::fillOptions(req.options, RequestOptions{}, 0, arena);
    writeBytes("dds_request", lying ? "regress-stereo-camera-info-100000px" : stereo_pair ? "seed-stereo" : "seed-depth",
               fuzz::serialize(objrec_msg_dds__RecognitionRequest__desc, &req));
  }
  // IMAGE: one bgr8 image, its camera_info, a primitive as the candidate (the harness's library holds "pipe").
  {
    dds::RecognitionRequestMsg req{};
    req.request_id = arena.str("r5");
    req.client_id = arena.str("fuzz");
    req.header = header(arena);
    req.input_kind = objrec_msg_dds__InputKind_Constants_IMAGE;
    const stereo::Image pixels = image(CV_8UC3, stereo::Encoding::Bgr8, 70);  // borrowed until serialised
    auto* images = arena.array<dds::ImageMsg>(1);
    auto* infos = arena.array<dds::CameraInfoMsg>(1);
    dds::fillImage(images[0], pixels, req.header, arena);
    dds::fillCameraInfo(infos[0], camera("rov", 0), req.header, arena);
    dds::setSequence(req.images, images, 1);
    dds::setSequence(req.camera_infos, infos, 1);
    RequestOptions o;
    o.candidate_objects = {"pipe"};
    dds::fillOptions(req.options, o, 0, arena);
    writeBytes("dds_request", "seed-image", fuzz::serialize(objrec_msg_dds__RecognitionRequest__desc, &req));
  }
}

void enrolments() {
  dds::Arena arena;
  const PointCloud2Buffer buf = toPointCloud2(patch(false));
  const struct { const char* name; std::uint8_t op; } ops[] = {
      {"seed-add-view", objrec_msg_dds__EnrolmentOp_Constants_ADD_VIEW},
      {"seed-remove-view", objrec_msg_dds__EnrolmentOp_Constants_REMOVE_VIEW},
      {"seed-remove-object", objrec_msg_dds__EnrolmentOp_Constants_REMOVE_OBJECT},
      {"seed-import", objrec_msg_dds__EnrolmentOp_Constants_IMPORT_DATASET}};
  for (const auto& o : ops) {
    dds::EnrolmentRequestMsg req{};
    req.request_id = arena.str("e1");
    req.client_id = arena.str("fuzz");
    req.operation = o.op;
    req.object = arena.str("mug");
    req.view = arena.str("front");
    req.source = arena.str("");
    req.dataset_dir = arena.str(o.op == objrec_msg_dds__EnrolmentOp_Constants_IMPORT_DATASET ? "/data/set" : "");
    if (o.op == objrec_msg_dds__EnrolmentOp_Constants_ADD_VIEW) {
      auto* frames = arena.array<dds::PointCloud2Msg>(1);
      dds::fillCloud(frames[0], buf, header(arena), arena);
      dds::setSequence(req.frames, frames, 1);
      req.has_viewpoint = true;
      req.viewpoint.z = -0.5;
    }
    writeBytes("dds_enrolment", o.name, fuzz::serialize(objrec_msg_dds__EnrolmentRequest__desc, &req));
  }
}

void texts() {
  writeText("config_yaml", "seed-config.yaml", configToYaml(Config{}, false));
  writeText("config_yaml", "seed-stereo.yaml", stereo::stereoParamsToYaml(stereo::StereoParams{}, false));
  writeText("camera_info_yaml", "seed-left.yaml", stereo::cameraInfoToYaml(camera("left", 0)));
  writeText("camera_info_yaml", "seed-right.yaml", stereo::cameraInfoToYaml(camera("right", -1.0)));
  // docs/stereo.md's Middlebury 2014 example (the format has no writer in objrec).
  writeText("middlebury_calib", "seed-calib.txt",
            "cam0=[1038.018 0 322.037; 0 1038.018 243.393; 0 0 1]\n"
            "cam1=[1038.018 0 375.308; 0 1038.018 243.393; 0 0 1]\n"
            "doffs=53.271\nbaseline=176.252\nwidth=718\nheight=496\nndisp=73\nisint=0\nvmin=8\nvmax=65\n"
            "dyavg=0\ndymax=0\n");
  // The columns objrec-datagen writes and objrec-eval reads: a known object, an unknown one, a quoted id.
  writeText("queries_csv", "seed-queries.csv",
            "id,object,tx,ty,tz,qx,qy,qz,qw,kind\n"
            "q0000,mug,0.01,-0.02,0.6,0,0,0.3826834,0.9238795,isolated\n"
            "q0001,unknown,,,,,,,,isolated\n"
            "\"q0002\",bowl,0,0,0.55,0,0,0,1,scene\n");
}

void recordings() {
  const fs::path p = folder("recording") / "seed-two-clouds.objrec";
  RecordingWriter w(p.string());
  for (bool colour : {false, true}) {
    RecordedCloud r;
    r.received_ns = 1700000000000000000 + colour;
    r.stamp_sec = 1700000000;
    r.topic = "/camera/points";
    r.cloud = toPointCloud2(patch(colour));
    w.write(r);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: objrec-fuzz-seeds OUT   (writes OUT/<harness>/seed-*)\n";
    return 2;
  }
  g_out = argv[1];
  try {
    clouds();
    ros2();
    requests();
    enrolments();
    texts();
    recordings();
  } catch (const std::exception& e) {
    std::cerr << "objrec-fuzz-seeds: " << e.what() << "\n";
    return 1;
  }
  std::cout << "seeds written to " << g_out.string() << "\n";
  return 0;
}
