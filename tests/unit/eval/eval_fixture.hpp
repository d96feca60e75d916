// A tiny dataset folder with a deterministic recogniser built from its ground truth (deliberate errors), shared
// by the driver and output tests.
#pragma once

#include "eval_test_util.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/eval/evaluate.hpp"
#include "objrec/pose.hpp"

#include <fstream>
#include <sstream>

namespace objrec::eval::test {

namespace fs = std::filesystem;
using Eigen::Isometry3d;
using Eigen::Vector3d;

inline Isometry3d pose(double angle_deg, const Vector3d& axis, const Vector3d& t) {
  Isometry3d T = Isometry3d::Identity();
  T.translate(t);
  T.rotate(Eigen::AngleAxisd(angle_deg * M_PI / 180, axis.normalized()));
  return T;
}

inline std::string csvPose(const Isometry3d& T) {
  const PoseTQ p = toPoseTQ(T);
  std::ostringstream s;
  s.precision(10);
  s << p.t.x() << "," << p.t.y() << "," << p.t.z() << "," << p.q.x() << "," << p.q.y() << "," << p.q.z() << ","
    << p.q.w();
  return s.str();
}

/// models: box (rectangular, D2 symmetric) and ell (asymmetric L); queries:
///   box_ok       box, answered right with the exact pose
///   box_flip     box, answered right but turned by 180 degrees about its x axis (a symmetry: pose correct)
///   box_off      box, answered right with a pose 3 cm off (pose wrong)
///   ell_wrong    ell, answered "box" (wrong identity; the exhaustive run gets it right)
///   ell_rej      ell, rejected with best candidate ell at score 0.3
///   other_rej    unknown object, rejected (best candidate box at 0.2)
///   other_fa     unknown object, accepted as ell (false accept)
///   broken       box, the recogniser throws
///   scene        box and ell in one cloud, both answered right
struct Fixture {
  TempDir dir{"evaluate"};
  std::map<std::string, std::vector<std::pair<std::string, Isometry3d>>> truth;
  Points3f box = boxSurface(0.04, 0.06, 0.10, 0.004);
  Points3f ell = lShape(0.10, 0.06, 0.02, 0.01, 0.004);

  Fixture() {
    const fs::path root = dir.path();
    fs::create_directories(root / "models/box");
    fs::create_directories(root / "models/ell");
    fs::create_directories(root / "queries");
    saveCloud((root / "models/box/all.pcd").string(), box);
    saveCloud((root / "models/ell/all.pcd").string(), ell);
    const Isometry3d T = pose(30, {1, 2, 0}, {0.05, -0.02, 0.7});
    truth["box_ok"] = {{"box", T}};
    truth["box_flip"] = {{"box", T}};
    truth["box_off"] = {{"box", T}};
    truth["ell_wrong"] = {{"ell", T}};
    truth["ell_rej"] = {{"ell", T}};
    truth["other_rej"] = {{kUnknownObject, T}};
    truth["other_fa"] = {{kUnknownObject, T}};
    truth["broken"] = {{"box", T}};
    truth["scene"] = {{"box", pose(0, {0, 0, 1}, {-0.2, 0, 0.8})}, {"ell", pose(90, {0, 0, 1}, {0.2, 0, 0.8})}};
    std::ofstream csv(root / "queries.csv");
    csv << "id,object,tx,ty,tz,qx,qy,qz,qw,generator_note\n";
    for (const char* id : {"box_ok", "box_flip", "box_off", "ell_wrong", "ell_rej", "other_rej", "other_fa", "broken", "scene"}) {
      Points3f cloud;
      for (const auto& [object, Tq] : truth[id]) {
        csv << id << "," << object << "," << csvPose(Tq) << ",x\n";
        const Points3f& model = object == "ell" ? ell : box;  // the unknown object looks like a box here
        for (const auto& p : transformed(model, Tq)) cloud.push_back(p);
      }
      saveCloud((root / "queries" / (std::string(id) + ".pcd")).string(), cloud);
    }
  }

  static ClusterResult cluster(const std::string& object, bool valid, double score, const Isometry3d& T) {
    ClusterResult c;
    c.valid = valid;
    c.object = valid ? object : kUnknownObject;
    c.best_candidate = object;
    c.score = score;
    c.fitness = score;
    c.T_sensor_object = T;
    c.cluster_centroid = T.translation().cast<float>();
    c.shortlist_size = 4;
    return c;
  }

  /// The deterministic recogniser; `exhaustive` fixes ell_wrong. Records the cloud sizes it saw.
  RecognizeFn recogniser(bool exhaustive, std::map<std::string, std::size_t>* sizes = nullptr) const {
    return [this, exhaustive, sizes](const PointCloud& cloud, const std::string& query_id) {
      if (sizes) (*sizes)[query_id] = cloud.size();
      const std::string id = query_id.substr(0, query_id.find('@'));
      const auto& rows = truth.at(id);
      const Isometry3d T = rows.front().second;
      RecognitionOutput out;
      if (id == "box_ok") out.clusters = {cluster("box", true, 0.9, T)};
      if (id == "box_flip") out.clusters = {cluster("box", true, 0.85, T * pose(180, {1, 0, 0}, {0, 0, 0}))};
      if (id == "box_off") out.clusters = {cluster("box", true, 0.8, T * pose(0, {0, 0, 1}, {0.03, 0, 0}))};
      if (id == "ell_wrong") out.clusters = {exhaustive ? cluster("ell", true, 0.75, T) : cluster("box", true, 0.7, T)};
      if (id == "ell_rej") out.clusters = {cluster("ell", false, 0.3, T)};
      if (id == "other_rej") out.clusters = {cluster("box", false, 0.2, T)};
      if (id == "other_fa") out.clusters = {cluster("ell", true, 0.6, T)};
      if (id == "broken") throw Error(ErrorCode::InvalidInput, "cloud too small");
      if (id == "scene") out.clusters = {cluster("box", true, 0.95, rows[0].second), cluster("ell", true, 0.65, rows[1].second)};
      return out;
    };
  }
};

}  // namespace objrec::eval::test
