// objrec-datagen-preview: a contact sheet of rendered objects (shaded, textured intensity), to look at the
// catalogue, at loaded meshes, or at a dataset scene layout by eye. Writes a PNG.
#include "objrec/datagen/mesh_io.hpp"
#include "objrec/datagen/render.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/views.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>

namespace dg = objrec::datagen;

int main(int argc, char** argv) {
  CLI::App app{"objrec-datagen-preview: render objects into a PNG contact sheet"};
  std::string out, meshes, names, cloud;
  float elevation = 30.f, distance = 0.6f;
  bool depth = false;
  app.add_option("--out", out, "PNG file to write")->required();
  app.add_option("--objects", names, "comma-separated names (default: the whole catalogue)");
  app.add_option("--meshes", meshes, "folder of .off/.stl meshes for names that are not catalogue shapes");
  app.add_option("--elevation", elevation, "camera elevation [deg]");
  app.add_option("--distance", distance, "camera distance [m]");
  app.add_flag("--depth", depth, "show depth instead of intensity");
  app.add_option("--cloud", cloud, "instead: project this camera-frame query cloud (.pcd/.ply) with the default camera");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!cloud.empty()) {  // depth image of a query: nearest point per pixel, near = bright
      const objrec::PointCloud pc = objrec::loadCloud(cloud);
      const dg::CameraIntrinsics cam;
      cv::Mat z(cam.height, cam.width, CV_32F, cv::Scalar(1e9f));
      for (const auto& p : pc.points) {
        if (!p.allFinite() || p.z() <= 0) continue;
        const Eigen::Vector2f uv = cam.project(p);
        const int u = int(std::lround(uv.x())), v = int(std::lround(uv.y()));
        if (u >= 0 && v >= 0 && u < cam.width && v < cam.height) z.at<float>(v, u) = std::min(z.at<float>(v, u), p.z());
      }
      cv::Mat img(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
      for (int v = 0; v < cam.height; ++v)
        for (int u = 0; u < cam.width; ++u)
          if (z.at<float>(v, u) < 1e8f)
            img.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(255.f * (1.4f - z.at<float>(v, u)));
      if (!cv::imwrite(out, img)) throw objrec::Error(objrec::ErrorCode::Io, "cannot write '" + out + "'");
      std::printf("%zu points\n", pc.size());
      return 0;
    }
    std::vector<std::string> list;
    if (names.empty())
      for (const auto& s : dg::shapeCatalogue()) list.push_back(s.name);
    else {
      std::stringstream ss(names);
      for (std::string n; std::getline(ss, n, ',');) list.push_back(n);
    }
    dg::CameraIntrinsics cam;
    cam.width = 320, cam.height = 240, cam.fx = cam.fy = 262.5f, cam.cx = 159.5f, cam.cy = 119.5f;
    const int cols = 6, rows = (static_cast<int>(list.size()) + cols - 1) / cols;
    cv::Mat sheet(rows * cam.height, cols * cam.width, CV_8UC1, cv::Scalar(40));
    for (std::size_t k = 0; k < list.size(); ++k) {
      const dg::Mesh mesh = dg::isCatalogueShape(list[k]) ? dg::makeShape(list[k])
                                                          : dg::loadMeshNormalized(dg::findMeshFile(meshes, list[k]), 0.2f);
      const float el = elevation * 3.14159265f / 180.f;
      const Eigen::Vector3f eye = distance * Eigen::Vector3f(std::cos(el) * 0.8f, -std::cos(el) * 0.6f, std::sin(el));
      const auto frame = dg::render(cam, {{&mesh, dg::lookAt(eye, Eigen::Vector3f::Zero()).inverse(), int(k)}});
      cv::Mat tile = sheet(cv::Rect(int(k % cols) * cam.width, int(k / cols) * cam.height, cam.width, cam.height));
      for (int v = 0; v < cam.height; ++v)
        for (int u = 0; u < cam.width; ++u) {
          const std::size_t i = std::size_t(v) * cam.width + u;
          if (!frame.hit(i)) continue;
          const float value = depth ? 1.f - (frame.depth[i] - (distance - 0.15f)) / 0.3f : frame.intensity[i];
          tile.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(255.f * value);
        }
      cv::putText(tile, list[k], {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255), 1);
      std::printf("%-18s %6zu triangles\n", list[k].c_str(), mesh.triangleCount());
    }
    if (!cv::imwrite(out, sheet)) throw objrec::Error(objrec::ErrorCode::Io, "cannot write '" + out + "'");
    return 0;
  } catch (const objrec::Error& e) {
    std::fprintf(stderr, "objrec-datagen-preview: %s\n", e.what());
    return objrec::exitCodeFor(e.code());
  }
}
