// objrec-replay: publishes a recording (objrec-record's file) or a folder of PCD/PLY files at a chosen rate,
// either as recognition requests to objrec-service (objrec::Client, default) or on the ROS 2 points topic, and
// can save the answers and compare them with an earlier run's.
//
//   objrec-replay [--domain N] [--interface lo] [--security DIR] [--mode request|ros] [--rate HZ] [--repeat N] [--timeout-ms T]
//                 [--min-readers N] [--save OUT.jsonl] [--compare PREVIOUS.jsonl] RECORDING.orec|FOLDER
//
// Clouds go one at a time, in order: each waits for its answer (up to --timeout-ms), and with --rate the next is
// sent no earlier than 1/HZ after the previous one (0 = as soon as the answer came).
//   request  objrec/request -> objrec/result/<client>: status and every recognised object with its pose
//   ros      rt/objrec/points -> rt/objrec/detections, matched by header stamp and frame_id (a recording keeps its
//            headers; files get the current time); class_id, score and pose of each detection. It starts once
//            --min-readers readers (default 1: the service; 2 with a recorder) have matched the points topic.
// --save writes one JSON document per cloud (JSON Lines): {"index", "id", "stamp", "status", "objects":
// [{"object", "score", "t": [x,y,z], "q": [x,y,z,w]}], "latency_ms"}. --compare reads such a file and reports
// every cloud whose status, objects, poses (1e-6) or scores (1e-6) differ; latency is not compared.
// Exit codes: 0 ok (and no differences), 1 results differ from --compare, 2 bad option or input, 3 file not
// found, 5 DDS or file error, 7 no service or a cloud without an answer in time.
#include "cli_common.hpp"

#include "objrec/client.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "objrec/recording.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

namespace {

namespace fs = std::filesystem;
using objrec::Error;
using objrec::ErrorCode;
using ojson = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr int kExitDifferent = 1;
constexpr double kTolerance = 1e-6;

struct Options {
  std::string input, mode = "request", save, compare, interface, security;
  int domain = 0;
  double rate = 0;
  int repeat = 1;
  int timeout_ms = 10000;
  int min_readers = 1;
};

/// One cloud to send: from a recording (with its header) or from a file.
struct Item {
  std::string id;
  objrec::PointCloud2Buffer cloud;
  std::optional<std::pair<std::int32_t, std::uint32_t>> stamp;  // the recorded header stamp
};

std::vector<Item> loadItems(const std::string& input) {
  std::vector<Item> items;
  std::error_code ec;
  if (fs::is_directory(input, ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(input)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file() && (ext == ".pcd" || ext == ".ply")) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw Error(ErrorCode::InvalidInput, "folder '" + input + "' holds no .pcd or .ply files");
    for (const auto& f : files) {
      Item it;
      it.id = f.stem().string();
      it.cloud = objrec::toPointCloud2(objrec::loadCloudChecked(f.string()));
      items.push_back(std::move(it));
    }
    return items;
  }
  objrec::RecordingReader reader(input);
  while (auto r = reader.next()) {
    Item it;
    char id[32];
    std::snprintf(id, sizeof id, "%06zu", items.size());
    it.id = id;
    it.cloud = std::move(r->cloud);
    it.stamp = std::make_pair(r->stamp_sec, r->stamp_nanosec);
    items.push_back(std::move(it));
  }
  if (reader.truncated()) spdlog::warn("{}: the last record is truncated (the recorder was stopped mid-write); ignored", input);
  if (items.empty()) throw Error(ErrorCode::InvalidInput, "recording '" + input + "' holds no clouds");
  return items;
}

ojson poseJson(const Eigen::Isometry3d& T) {
  const objrec::PoseTQ p = objrec::toPoseTQ(T);
  return {{"t", {p.t.x(), p.t.y(), p.t.z()}}, {"q", {p.q.x(), p.q.y(), p.q.z(), p.q.w()}}};
}

/// The answer of one cloud, as saved and compared.
struct Answer {
  std::string status;
  ojson objects = ojson::array();
  double latency_ms = 0;
  std::optional<ErrorCode> failure;  // no answer in time, refused, ...
};

// ---- request mode: objrec::Client ---------------------------------------------------------------------------

class RequestSender {
 public:
  explicit RequestSender(const Options& o) : timeout_(o.timeout_ms) {
    objrec::ClientOptions c;
    c.domain = o.domain;
    c.network_interface = o.interface;
    c.security_folder = o.security;
    c.discovery_timeout = timeout_;
    client_ = std::make_unique<objrec::Client>(c);
    if (!client_->waitForService(timeout_))
      throw Error(ErrorCode::Timeout, "no objrec-service found on domain " + std::to_string(o.domain) + " within " +
                                          std::to_string(o.timeout_ms) + " ms");
  }
  Answer send(const Item& item) {
    const objrec::RecognitionReply r = client_->recognize(item.cloud, {}, timeout_);
    Answer a;
    a.status = objrec::toString(r.status);
    a.latency_ms = r.round_trip_ms;
    if (!r.ok()) {
      a.failure = objrec::errorCodeOf(r.status);
      spdlog::error("{}: {}: {}", item.id, a.status, r.message);
    }
    for (const auto& c : r.output.clusters) {
      if (!c.valid || c.object == objrec::kUnknownObject) continue;
      const ojson pose = poseJson(c.T_sensor_object);
      ojson j = {{"object", c.object}, {"score", c.score}, {"t", pose["t"]}, {"q", pose["q"]}};
      a.objects.push_back(std::move(j));
    }
    return a;
  }

 private:
  milliseconds timeout_;
  std::unique_ptr<objrec::Client> client_;
};

// ---- ros mode: the ROS 2 topics, as a ROS 2 node would use them ------------------------------------------------

class RosSender {
 public:
  explicit RosSender(const Options& o) : timeout_(o.timeout_ms) {
    namespace dds = objrec::dds;
    dds::DdsSettings s;
    s.domain_id = o.domain;
    s.network_interface = o.interface;
    s.security_folder = o.security;
    participant_ = dds::Participant(dds::Domain::acquire(s));
    points_ = dds::Topic<dds::PointCloud2Msg>(participant_, dds::topics::kRosPoints);
    detections_ = dds::Topic<dds::Detection3DArrayMsg>(participant_, dds::topics::kRosDetections);
    dds::Qos q;
    dds::topics::rosDefaultQos(q);
    writer_ = dds::Writer<dds::PointCloud2Msg>(participant_, points_, q);
    reader_ = dds::Reader<dds::Detection3DArrayMsg>(participant_, detections_, q);
    const auto end = Clock::now() + timeout_;
    // Volatile topic: a reader that is not matched yet would miss the first clouds, so wait for all of them.
    const auto ready = [&] {
      return writer_.matched().current >= std::uint32_t(o.min_readers) && reader_.matched().current > 0;
    };
    while (Clock::now() < end && !ready()) std::this_thread::sleep_for(milliseconds(10));
    if (!ready())
      throw Error(ErrorCode::Timeout, "not " + std::to_string(o.min_readers) + " reader(s) of " + dds::topics::kRosPoints +
                                          " and a writer of " + dds::topics::kRosDetections +
                                          " (objrec-service) on domain " + std::to_string(o.domain) + " within " +
                                          std::to_string(o.timeout_ms) + " ms");
  }
  ~RosSender() {
    reader_ = {};
    writer_ = {};
    detections_ = {};
    points_ = {};
    participant_.reset();
  }

  Answer send(const Item& item) {
    namespace dds = objrec::dds;
    dds::Arena arena;
    dds::HeaderMsg header = dds::makeHeader(item.cloud.frame_id, arena);
    if (item.stamp) {
      header.stamp.sec = item.stamp->first;
      header.stamp.nanosec = item.stamp->second;
    }
    dds::PointCloud2Msg msg{};
    dds::fillCloud(msg, item.cloud, header, arena);
    const auto t0 = Clock::now();
    writer_.write(msg);
    Answer a;
    const auto end = t0 + timeout_;
    while (Clock::now() < end) {
      dds::Sample<dds::Detection3DArrayMsg> d;
      while (reader_.takeValid(d)) {
        if (d->header.stamp.sec != header.stamp.sec || d->header.stamp.nanosec != header.stamp.nanosec ||
            dds::str(d->header.frame_id) != item.cloud.frame_id)
          continue;  // an answer to someone else's cloud
        a.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        a.status = d->detections._length ? "OK" : "NO_DETECTIONS";
        for (std::uint32_t i = 0; i < d->detections._length; ++i) {
          const auto& det = d->detections._buffer[i];
          if (det.results._length == 0) continue;
          const auto& h = det.results._buffer[0];
          const auto& p = h.pose.pose;
          a.objects.push_back({{"object", dds::str(h.hypothesis.class_id)},
                               {"score", h.hypothesis.score},
                               {"t", {p.position.x, p.position.y, p.position.z}},
                               {"q", {p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w}}});
        }
        return a;
      }
      std::this_thread::sleep_for(milliseconds(2));
    }
    a.status = "TIMEOUT";
    a.failure = ErrorCode::Timeout;
    spdlog::error("{}: no Detection3DArray for stamp {}.{:09d} within {} ms", item.id, header.stamp.sec,
                  header.stamp.nanosec, timeout_.count());
    return a;
  }

 private:
  milliseconds timeout_;
  objrec::dds::Participant participant_;
  objrec::dds::Topic<objrec::dds::PointCloud2Msg> points_;
  objrec::dds::Topic<objrec::dds::Detection3DArrayMsg> detections_;
  objrec::dds::Writer<objrec::dds::PointCloud2Msg> writer_;
  objrec::dds::Reader<objrec::dds::Detection3DArrayMsg> reader_;
};

// ---- comparison ----------------------------------------------------------------------------------------------

std::vector<ojson> readJsonl(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(fs::exists(path) ? ErrorCode::Io : ErrorCode::NotFound, "cannot read '" + path + "'");
  std::vector<ojson> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    try {
      out.push_back(ojson::parse(line));
    } catch (const std::exception& e) {
      throw Error(ErrorCode::InvalidInput, path + ":" + std::to_string(n) + ": not JSON: " + e.what());
    }
  }
  return out;
}

bool near(const ojson& a, const ojson& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(std::abs(a[i].get<double>() - b[i].get<double>()) <= kTolerance)) return false;
  return true;
}

/// Differences between a previous and a current document of the same cloud ("" = the same).
std::string difference(const ojson& prev, const ojson& now) {
  if (prev.value("status", "") != now.value("status", ""))
    return "status " + prev.value("status", "") + " -> " + now.value("status", "");
  const ojson& a = prev["objects"];
  const ojson& b = now["objects"];
  if (a.size() != b.size()) return std::to_string(a.size()) + " object(s) -> " + std::to_string(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string na = a[i].value("object", ""), nb = b[i].value("object", "");
    if (na != nb) return "object " + std::to_string(i) + ": " + na + " -> " + nb;
    if (!near(a[i]["t"], b[i]["t"]) || !near(a[i]["q"], b[i]["q"]))
      return "pose of " + na + ": " + a[i]["t"].dump() + a[i]["q"].dump() + " -> " + b[i]["t"].dump() + b[i]["q"].dump();
    if (!(std::abs(a[i]["score"].get<double>() - b[i]["score"].get<double>()) <= kTolerance))
      return "score of " + na + ": " + a[i]["score"].dump() + " -> " + b[i]["score"].dump();
  }
  return "";
}

int run(const Options& o) {
  if (o.mode != "request" && o.mode != "ros") throw Error(ErrorCode::InvalidInput, "--mode must be request or ros, got '" + o.mode + "'");
  if (o.rate < 0) throw Error(ErrorCode::InvalidInput, "--rate must be >= 0 (0 = as fast as answers come)");
  if (o.repeat < 1) throw Error(ErrorCode::InvalidInput, "--repeat must be >= 1");
  if (o.timeout_ms < 1) throw Error(ErrorCode::InvalidInput, "--timeout-ms must be >= 1");
  if (o.min_readers < 1) throw Error(ErrorCode::InvalidInput, "--min-readers must be >= 1");
  std::vector<ojson> previous;
  if (!o.compare.empty()) previous = readJsonl(o.compare);
  const std::vector<Item> items = loadItems(o.input);
  std::ofstream save;
  if (!o.save.empty()) {
    save.open(o.save, std::ios::trunc);
    if (!save) throw Error(ErrorCode::Io, "cannot write '" + o.save + "'");
  }

  std::unique_ptr<RequestSender> requests;
  std::unique_ptr<RosSender> ros;
  if (o.mode == "request") requests = std::make_unique<RequestSender>(o);
  else ros = std::make_unique<RosSender>(o);

  const auto period = o.rate > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate))
                                 : Clock::duration::zero();
  std::optional<ErrorCode> first_failure;
  std::size_t index = 0, differences = 0, late = 0;
  std::vector<double> latencies;
  auto next = Clock::now();
  for (int pass = 0; pass < o.repeat; ++pass) {
    for (const Item& item : items) {
      std::this_thread::sleep_until(next);
      if (Clock::now() > next + period && period > Clock::duration::zero()) ++late;
      next = Clock::now() + period;
      const Answer a = requests ? requests->send(item) : ros->send(item);
      if (a.failure && !first_failure) first_failure = a.failure;
      if (!a.failure) latencies.push_back(a.latency_ms);
      ojson doc = {{"index", index}, {"id", item.id}};
      doc["stamp"] = item.stamp ? std::to_string(item.stamp->first) + "." + std::to_string(item.stamp->second) : "";
      doc["status"] = a.status;
      doc["objects"] = a.objects;
      doc["latency_ms"] = std::round(a.latency_ms * 100) / 100;
      if (save) save << doc.dump() << "\n" << std::flush;
      if (!o.compare.empty()) {
        std::string diff;
        if (index >= previous.size()) diff = "not in " + o.compare + " (it has " + std::to_string(previous.size()) + " clouds)";
        else if (previous[index].value("id", "") != item.id)
          diff = "is cloud '" + previous[index].value("id", "") + "' in " + o.compare;
        else diff = difference(previous[index], doc);
        if (!diff.empty()) {
          ++differences;
          std::cerr << "objrec-replay: difference at cloud " << index << " (" << item.id << "): " << diff << "\n";
        }
      }
      ++index;
    }
  }
  if (!o.compare.empty() && previous.size() > index) {
    ++differences;
    std::cerr << "objrec-replay: difference: " << o.compare << " has " << previous.size() << " clouds, this run " << index << "\n";
  }
  std::sort(latencies.begin(), latencies.end());
  auto pct = [&](double p) { return latencies.empty() ? 0.0 : latencies[std::size_t(p * double(latencies.size() - 1) + 0.5)]; };
  spdlog::info("replayed {} cloud(s) ({} mode), {} answered, latency p50 {:.1f} ms p95 {:.1f} ms{}{}", index, o.mode,
               latencies.size(), pct(0.5), pct(0.95), late ? ", " + std::to_string(late) + " sent late for --rate" : "",
               o.compare.empty() ? "" : ", " + std::to_string(differences) + " difference(s) from " + o.compare);
  if (differences) return kExitDifferent;
  return first_failure ? objrec::exitCodeFor(*first_failure) : 0;
}

}  // namespace

int main(int argc, char** argv) {
  objrec::cli::setupLogging("objrec-replay");
  CLI::App app{"objrec-replay: send a recording or a folder of clouds to objrec-service, save and compare the answers"};
  app.footer("Exit codes: 0 ok, 1 results differ from --compare, 2 bad option or input, 3 not found, 5 DDS or file "
             "error, 7 no service or no answer in time.");
  Options o;
  bool verbose = false;
  app.add_option("input", o.input, "recording (objrec-record) or folder of .pcd/.ply files")->required();
  app.add_option("--domain", o.domain, "DDS domain of the service")->capture_default_str();
  app.add_option("--interface", o.interface, "network interface for DDS ('lo' = loopback only)");
  app.add_option("--security", o.security, "DDS Security identity folder (scripts/make-security.sh DIR: DIR/recognizer)");
  app.add_option("--mode", o.mode, "request: objrec/request via objrec::Client; ros: rt/objrec/points")->capture_default_str();
  app.add_option("--rate", o.rate, "clouds per second at most (0 = each as soon as the previous is answered)");
  app.add_option("--repeat", o.repeat, "play the input this many times")->capture_default_str();
  app.add_option("--timeout-ms", o.timeout_ms, "wait for the service, and for each answer")->capture_default_str();
  app.add_option("--min-readers", o.min_readers,
                 "ros mode: wait until this many readers (the service, a recorder, ...) have matched the points topic")
      ->capture_default_str();
  app.add_option("--save", o.save, "write the answers as JSON Lines");
  app.add_option("--compare", o.compare, "compare the answers with an earlier --save file; differences: exit 1");
  app.add_flag("-v,--verbose", verbose, "debug logging");
  return objrec::cli::run(app, argc, argv, [&]() -> int {
    objrec::cli::setVerbose(verbose);
    return run(o);
  });
}
