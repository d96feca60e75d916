// objrec-realscans: leave-one-scan-out dataset folders from real range scans with a ground-truth alignment file
// (the Stanford scanning repository's .conf: `bmesh FILE tx ty tz qx qy qz qw`, T_world_scan with qw's sign
// flipped, see ../shared/data/README.md).
//
// For every scan k it writes DIR/<object>-<scan>/ in the dataset format (docs/dataset-format.md of the shared
// docs): models/<object>/<scan>.pcd for every other scan, moved into the world (object) frame with the scanner's
// viewpoint; models/<name>/... of any --distractors dataset folder, copied; and one query, scan k in a sensor
// frame at the origin looking along +z, with its true pose T_sensor_object = T_sensor_scan * T_world_scan^-1.
// Nothing is tuned on these folders: they are real data held out for reporting.
#include "objrec/cloud_io.hpp"
#include "objrec/datagen/pcd_writer.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using objrec::Error;
using objrec::ErrorCode;

namespace {

struct Scan {
  std::string file;            ///< as named in the conf
  Eigen::Isometry3d T_world_scan;
};

std::vector<Scan> readConf(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::NotFound, "cannot read the alignment file " + path);
  std::vector<Scan> scans;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string kw, file;
    double tx, ty, tz, qx, qy, qz, qw;
    if (!(ss >> kw) || kw != "bmesh") continue;
    if (!(ss >> file >> tx >> ty >> tz >> qx >> qy >> qz >> qw))
      throw Error(ErrorCode::InvalidInput, path + ": malformed bmesh line '" + line + "'");
    objrec::PoseTQ p;
    p.t = {tx, ty, tz};
    p.q = Eigen::Quaterniond(-qw, qx, qy, qz);  // the scans line up only with qw's sign flipped
    p.q.normalize();
    scans.push_back({file, objrec::toIsometry(p)});
  }
  if (scans.size() < 2) throw Error(ErrorCode::InvalidInput, path + ": needs at least two bmesh lines");
  return scans;
}

std::string stem(const std::string& file) { return fs::path(file).stem().string(); }

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-realscans: leave-one-scan-out dataset folders from real range scans and their alignment file"};
  std::string conf, object, out, distractors;
  double range = 0.6;
  bool force = false;
  app.add_option("--conf", conf, "alignment file (bmesh FILE tx ty tz qx qy qz qw); scans are read beside it")->required();
  app.add_option("--object", object, "object name for models/ and queries.csv (e.g. bunny)")->required();
  app.add_option("--out", out, "output folder: one dataset folder per scan is written in it")->required();
  app.add_option("--distractors", distractors, "dataset folder whose models/ are copied into every fold as other objects");
  app.add_option("--range", range, "[m] the scanner's distance along the scan frame's +z (Cyberware: 0.6)");
  app.add_flag("--force", force, "overwrite existing fold folders");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const std::vector<Scan> scans = readConf(conf);
    const fs::path dir = fs::path(conf).parent_path();
    std::vector<objrec::PointCloud> clouds;
    for (const Scan& s : scans) {
      clouds.push_back(objrec::loadCloud((dir / s.file).string()));
      if (clouds.back().points.empty()) throw Error(ErrorCode::InvalidInput, s.file + " holds no points");
    }
    // The scanner looks along -z of the scan frame from `range`: the sensor at the origin looks along +z.
    Eigen::Isometry3d T_sensor_scan = Eigen::Isometry3d::Identity();
    T_sensor_scan.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T_sensor_scan.translation() = T_sensor_scan.linear() * Eigen::Vector3d(0, 0, -range);
    std::vector<fs::path> distractor_objects;
    if (!distractors.empty()) {
      const fs::path models = fs::path(distractors) / "models";
      if (!fs::is_directory(models)) throw Error(ErrorCode::NotFound, "no models/ folder in " + distractors);
      for (const auto& e : fs::directory_iterator(models))
        if (e.is_directory() && e.path().filename() != object) distractor_objects.push_back(e.path());
      std::sort(distractor_objects.begin(), distractor_objects.end());
    }
    for (std::size_t k = 0; k < scans.size(); ++k) {
      const fs::path fold = fs::path(out) / (object + "-" + stem(scans[k].file));
      if (fs::exists(fold)) {
        if (!force) throw Error(ErrorCode::InvalidInput, fold.string() + " exists (use --force)");
        fs::remove_all(fold);
      }
      fs::create_directories(fold / "models" / object);
      fs::create_directories(fold / "queries");
      for (std::size_t j = 0; j < scans.size(); ++j) {
        if (j == k) continue;
        objrec::Points3f pts = clouds[j].points;
        objrec::transformInPlace(pts, scans[j].T_world_scan.cast<float>());
        Eigen::Isometry3d T_world_scanner = scans[j].T_world_scan;
        T_world_scanner = T_world_scanner * T_sensor_scan.inverse();  // scanner pose in the world, looking along +z
        objrec::datagen::writePcdBinary((fold / "models" / object / (stem(scans[j].file) + ".pcd")).string(), pts,
                                        T_world_scanner.cast<float>());
      }
      for (const fs::path& d : distractor_objects)
        fs::copy(d, fold / "models" / d.filename(), fs::copy_options::recursive);
      objrec::Points3f query = clouds[k].points;
      objrec::transformInPlace(query, T_sensor_scan.cast<float>());
      objrec::datagen::writePcdBinary((fold / "queries" / "q0001.pcd").string(), query);
      const objrec::PoseTQ truth = objrec::toPoseTQ(T_sensor_scan * scans[k].T_world_scan.inverse());
      Eigen::Quaterniond q = truth.q;
      if (q.w() < 0) q.coeffs() *= -1;
      std::ofstream csv(fold / "queries.csv");
      csv << "id,object,tx,ty,tz,qx,qy,qz,qw\n"
          << "q0001," << object << ',' << num(truth.t.x()) << ',' << num(truth.t.y()) << ',' << num(truth.t.z()) << ','
          << num(q.x()) << ',' << num(q.y()) << ',' << num(q.z()) << ',' << num(q.w()) << '\n';
      nlohmann::ordered_json j;
      j["generator"] = "objrec-realscans";
      j["source"] = conf;
      j["held_out_scan"] = scans[k].file;
      j["objects"][object] = {{"enrolled", true}, {"source", "real scans"}, {"symmetry", "none"}};
      std::ofstream(fold / "dataset.json") << j.dump(2) << "\n";
      std::cout << fold.string() << "\n";
    }
    return 0;
  } catch (const Error& e) {
    std::cerr << "objrec-realscans: " << e.what() << "\n";
    return objrec::exitCodeFor(e.code());
  } catch (const std::exception& e) {
    std::cerr << "objrec-realscans: " << e.what() << "\n";
    return 70;
  }
}
