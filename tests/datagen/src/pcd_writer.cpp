#include "objrec/datagen/pcd_writer.hpp"

#include "objrec/error.hpp"

#include <cstdio>
#include <fstream>

namespace objrec::datagen {

void writePcdBinary(const std::string& path, const Points3f& points, const Eigen::Isometry3f& T_cloud_sensor) {
  Eigen::Quaternionf q(T_cloud_sensor.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.f;
  const Eigen::Vector3f t = T_cloud_sensor.translation();
  char viewpoint[256];
  std::snprintf(viewpoint, sizeof viewpoint, "VIEWPOINT %.7g %.7g %.7g %.7g %.7g %.7g %.7g\n", double(t.x()), double(t.y()),
                double(t.z()), double(q.w()), double(q.x()), double(q.y()), double(q.z()));
  const std::string n = std::to_string(points.size());
  const std::string header = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
                             "TYPE F F F\nCOUNT 1 1 1\nWIDTH " + n + "\nHEIGHT 1\n" + viewpoint + "POINTS " + n +
                             "\nDATA binary\n";
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(ErrorCode::Io, "cannot write '" + path + "'");
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  static_assert(sizeof(Eigen::Vector3f) == 12, "Vector3f must be three packed floats");
  out.write(reinterpret_cast<const char*>(points.data()), static_cast<std::streamsize>(points.size() * 12));
  out.close();
  if (!out) throw Error(ErrorCode::Io, "error while writing '" + path + "'");
}

}  // namespace objrec::datagen
