// PointCloud2-layout parsing, PCD/PLY files, and the error for every malformed input.
#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace objrec {
namespace {

PointCloud makeCloud(std::size_t n, bool rgb) {
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(float(i) * 0.01f, -float(i) * 0.02f, 0.5f + float(i) * 0.001f);
    if (rgb) c.rgb.push_back({std::uint8_t(i), std::uint8_t(2 * i), std::uint8_t(255 - i)});
  }
  c.width = std::uint32_t(n);
  c.height = 1;
  c.frame_id = "camera";
  return c;
}

std::string tempPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("objrec_cloud_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// The message of the InvalidInput error `fn` throws (fails the test when it does not throw one).
template <class Fn>
std::string invalidInputMessage(Fn fn) {
  try {
    fn();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error thrown";
  return "";
}

TEST(CloudIo, PointCloud2RoundTripKeepsPointsColourAndOrganization) {
  PointCloud c = makeCloud(12, true);
  c.width = 4;
  c.height = 3;
  c.points[5] = Eigen::Vector3f::Constant(std::nanf(""));
  const PointCloud2Buffer buf = toPointCloud2(c);
  EXPECT_EQ(buf.point_step, 16u);
  EXPECT_FALSE(buf.is_dense);
  const PointCloud back = fromPointCloud2(buf.view());
  ASSERT_EQ(back.size(), 12u);
  EXPECT_EQ(back.width, 4u);
  EXPECT_EQ(back.height, 3u);
  EXPECT_TRUE(back.organized());
  EXPECT_TRUE(std::isnan(back.points[5].x()));
  EXPECT_EQ(back.points[7], c.points[7]);
  EXPECT_EQ(back.rgb[7], c.rgb[7]);
}

TEST(CloudIo, ReadsFloat64CoordinatesBigEndianAndIntensity) {
  // x, y, z float64 big-endian, intensity uint16, with padding: point_step 32.
  PointCloud2View v;
  v.width = 2;
  v.height = 1;
  v.point_step = 32;
  v.row_step = 64;
  v.is_bigendian = true;
  v.fields = {{"x", 0, 8, 1}, {"y", 8, 8, 1}, {"z", 16, 8, 1}, {"intensity", 24, 4, 1}};
  std::vector<std::uint8_t> data(64, 0);
  const auto put = [&](std::size_t off, double value) {
    std::uint8_t b[8];
    std::memcpy(b, &value, 8);
    for (int i = 0; i < 8; ++i) data[off + std::size_t(i)] = b[7 - i];
  };
  put(0, 1.5); put(8, -2.0); put(16, 3.25);
  put(32, 0.5); put(40, 0.25); put(48, 1.0);
  data[24] = 0x01; data[25] = 0x02;  // 258 big-endian
  v.data = data.data();
  v.data_size = data.size();
  const PointCloud c = fromPointCloud2(v);
  EXPECT_FLOAT_EQ(c.points[0].x(), 1.5f);
  EXPECT_FLOAT_EQ(c.points[0].y(), -2.0f);
  EXPECT_FLOAT_EQ(c.points[1].z(), 1.0f);
  ASSERT_TRUE(c.hasIntensity());
  EXPECT_FLOAT_EQ(c.intensity[0], 258.f);
}

TEST(CloudIo, EveryMalformedLayoutIsRefusedWithItsReason) {
  const PointCloud2Buffer good = toPointCloud2(makeCloud(10, false));

  auto short_data = good;
  short_data.data.resize(good.data.size() - 5);
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(short_data.view()); }).find("data holds"), std::string::npos);

  auto bad_step = good;
  bad_step.point_step = 8;  // z at offset 8 no longer fits
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(bad_step.view()); }).find("does not fit in point_step"), std::string::npos);

  auto zero_step = good;
  zero_step.point_step = 0;
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(zero_step.view()); }).find("point_step is 0"), std::string::npos);

  auto row = good;
  row.row_step = 4;
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(row.view()); }).find("row_step"), std::string::npos);

  auto no_z = good;
  no_z.fields.pop_back();
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(no_z.view()); }).find("no x, y and z fields"), std::string::npos);

  auto int_coords = good;
  int_coords.fields[0].datatype = 5;
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(int_coords.view()); }).find("coordinates must be float32"), std::string::npos);

  auto unknown_type = good;
  unknown_type.fields[1].datatype = 42;
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(unknown_type.view()); }).find("unknown datatype 42"), std::string::npos);

  auto empty = good;
  empty.width = 0;
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(empty.view()); }).find("empty"), std::string::npos);

  auto absurd = good;
  absurd.width = 4'000'000'000u;
  absurd.height = 4'000'000'000u;
  EXPECT_NE(invalidInputMessage([&] { fromPointCloud2(absurd.view()); }).find("more than the limit"), std::string::npos);
}

TEST(CloudIo, AbsurdCoordinatesBecomeInvalidPoints) {
  PointCloud c = makeCloud(3, false);
  c.points[1] = {1e30f, 0.f, 0.f};
  const PointCloud back = fromPointCloud2(toPointCloud2(c).view());
  EXPECT_TRUE(std::isnan(back.points[1].x()));
  EXPECT_FLOAT_EQ(back.points[2].z(), c.points[2].z());
}

TEST(CloudIo, PcdAndPlyFilesRoundTrip) {
  const PointCloud c = makeCloud(50, true);
  for (const char* name : {"c.pcd", "c.ply"}) {
    const std::string path = tempPath(name);
    saveCloud(path, c);
    const PointCloud back = loadCloud(path);
    ASSERT_EQ(back.size(), c.size()) << name;
    EXPECT_NEAR((back.points[10] - c.points[10]).norm(), 0.f, 1e-6f) << name;
    ASSERT_TRUE(back.hasRgb()) << name;
    EXPECT_EQ(back.rgb[10], c.rgb[10]) << name;
  }
  // Points with normals.
  const std::string path = tempPath("n.pcd");
  saveCloud(path, c.points, Points3f(c.size(), Eigen::Vector3f::UnitZ()));
  EXPECT_EQ(loadCloud(path).size(), c.size());
}

TEST(CloudIo, UnreadableFilesGetClearErrors) {
  try {
    loadCloud("/nonexistent/cloud.pcd");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NotFound);
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
  const std::string text = tempPath("text.pcd");
  std::ofstream(text) << "this is not a point cloud\n";
  const std::string msg = invalidInputMessage([&] { loadCloud(text); });
  EXPECT_NE(msg.find(text), std::string::npos);
  EXPECT_NE(msg.find("not a PCD file"), std::string::npos) << msg;
  const std::string text_ply = tempPath("text.ply");
  std::ofstream(text_ply) << "solid cube\n";
  EXPECT_NE(invalidInputMessage([&] { loadCloud(text_ply); }).find("not a PLY file"), std::string::npos);
  const std::string other = tempPath("cloud.xyz");
  std::ofstream(other) << "1 2 3\n";
  EXPECT_NE(invalidInputMessage([&] { loadCloud(other); }).find("unknown extension"), std::string::npos);
}

// Headers that promise more than the file holds are refused before PCL allocates what they promise (WIDTH x
// HEIGHT overflowed; an ascii header could make PCL allocate gigabytes), and PLY headers are parsed strictly
// (scripts/fuzz.sh found PCL asserting on a list property that a mistyped line had put under the vertices).
TEST(CloudIo, HeadersThatPromiseTooMuchAreRefusedBeforePclReads) {
  const std::string fields = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  const auto pcd = [&](const std::string& name, const std::string& text) {
    const std::string path = tempPath(name);
    std::ofstream(path, std::ios::binary) << text;
    return invalidInputMessage([&] { loadCloud(path); });
  };
  EXPECT_NE(pcd("huge.pcd", fields + "WIDTH 9999999999\nHEIGHT 9999999999\nDATA ascii\n").find("more than the limit"),
            std::string::npos);
  EXPECT_NE(pcd("many.pcd", fields + "WIDTH 4000000\nHEIGHT 1\nPOINTS 4000000\nDATA ascii\n1 2 3\n").find("cannot hold 4000000 points"),
            std::string::npos);
  EXPECT_NE(pcd("half.pcd", fields + "WIDTH 2\nHEIGHT 1\nDATA ascii\n1 2\n").find("truncated"), std::string::npos);
  EXPECT_NE(pcd("f16.pcd", "FIELDS x y z\nSIZE 2 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n").find("SIZE 2 TYPE F"),
            std::string::npos);
  const std::string ply = tempPath("many.ply");
  std::ofstream(ply, std::ios::binary) << "ply\nformat ascii 1.0\nelement vertex 4000000\nproperty float x\n"
                                          "property float y\nproperty float z\nend_header\n1 2 3\n";
  EXPECT_NE(invalidInputMessage([&] { loadCloud(ply); }).find("cannot hold 4000000 vertices"), std::string::npos);
  const std::string huge_ply = tempPath("huge.ply");
  std::ofstream(huge_ply, std::ios::binary) << "ply\nformat binary_little_endian 1.0\nelement vertex 99999999999\n"
                                               "property float x\nproperty float y\nproperty float z\nend_header\n";
  EXPECT_NE(invalidInputMessage([&] { loadCloud(huge_ply); }).find("more than the limit"), std::string::npos);
  const std::string list_ply = tempPath("list.ply");
  std::ofstream(list_ply, std::ios::binary) << "ply\nformat ascii 1.0\nelement vertex 2\ntroperty fent face 1\n"
                                               "property list uchar int vertex_indices\nend_header\n1 2 3\n4 5 6\n";
  EXPECT_NE(invalidInputMessage([&] { loadCloud(list_ply); }).find("unknown keyword 'troperty'"), std::string::npos);
  // Found by fuzzing: PCL's reader loops over every declared item, so an element of 5e10 items without properties
  // (or whose items the data cannot hold) kept it busy for minutes.
  const std::string empty_items = tempPath("empty-items.ply");
  std::ofstream(empty_items, std::ios::binary) << "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
                                                  "property float x\nproperty float y\nproperty float z\n"
                                                  "element face 55555555550\nend_header\n" << std::string(12, '\0');
  EXPECT_NE(invalidInputMessage([&] { loadCloud(empty_items); }).find("element face declares 55555555550 items without properties"),
            std::string::npos);
  const std::string faces = tempPath("faces.ply");
  std::ofstream(faces, std::ios::binary) << "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
                                            "property float x\nproperty float y\nproperty float z\n"
                                            "element face 1000000\nproperty list uchar int vertex_indices\nend_header\n"
                                         << std::string(12 + 100, '\0');
  EXPECT_NE(invalidInputMessage([&] { loadCloud(faces); }).find("cannot hold the elements"), std::string::npos);
  // A well-formed ascii file still loads.
  const std::string ok = tempPath("ok.pcd");
  std::ofstream(ok, std::ios::binary) << fields << "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n";
  EXPECT_EQ(loadCloud(ok).size(), 2u);
}

// PCL's header parser reads on past DATA while lines look like keywords: a binary body starting with "COLUMNS"
// (PCD v0.5's FIELDS) redefined the fields, and the fuzzer's input made PCL allocate 100 TB. PCL now sees only the
// validated header, so the body is data whatever its bytes spell.
TEST(CloudIo, PcdBodyThatLooksLikeHeaderKeywordsIsReadAsData) {
  const std::string header = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                             "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n";
  std::string body = "COLUMNS x y\n";  // the first point's 12 bytes
  const float rest[6] = {1, 2, 3, 4, 5, 6};
  body.append(reinterpret_cast<const char*>(rest), sizeof rest);
  const std::string path = tempPath("columns.pcd");
  std::ofstream(path, std::ios::binary) << header << body;
  const PointCloud c = loadCloud(path);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.points[1], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(c.points[2], Eigen::Vector3f(4, 5, 6));
  // The fuzzer's input (COLUMNS after DATA; its FIELDS are "& y z") gets as far as objrec's check of the fields:
  // PCL read its 12 points instead of failing (or asking for 100 TB, which loadCloud reports as unreadable).
  const std::string found = std::string(OBJREC_FUZZ_CORPUS) + "/cloud_pcd/regress-columns-after-data.pcd";
  const std::string msg = invalidInputMessage([&] { loadCloud(found); });
  EXPECT_NE(msg.find("no x, y and z fields; its fields are: &, y, z"), std::string::npos) << msg;
}

// loadCloud reads the body itself (readBodyBinary / readBodyASCII at the validated offset): the formats PCL
// writes other than binary still load, point for point.
TEST(CloudIo, PclsCompressedAndAsciiPcdFilesLoad) {
  pcl::PointCloud<pcl::PointXYZ> pc;
  for (int i = 0; i < 500; ++i) pc.push_back(pcl::PointXYZ(0.01f * i, 1.0f, 2.0f + 0.001f * i));
  const std::string compressed = tempPath("compressed.pcd"), ascii = tempPath("ascii.pcd");
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(compressed, pc), 0);
  ASSERT_EQ(pcl::io::savePCDFileASCII(ascii, pc), 0);
  for (const std::string& path : {compressed, ascii}) {
    const PointCloud c = loadCloud(path);
    ASSERT_EQ(c.size(), pc.size()) << path;
    for (std::size_t i : {std::size_t(0), std::size_t(250), std::size_t(499)})
      EXPECT_NEAR((c.points[i] - pc[i].getVector3fMap()).norm(), 0.f, 1e-6f) << path << " point " << i;
  }
}

// Damaged files (truncated anywhere, bytes flipped in the header) give an error or a cloud, never a crash.
TEST(CloudIo, DamagedFilesNeverCrashTheReader) {
  const PointCloud c = makeCloud(400, true);
  int errors = 0, loaded = 0;
  for (const char* name : {"d.pcd", "d.ply"}) {
    const std::string good = tempPath(std::string("good_") + name);
    saveCloud(good, c);
    std::ifstream in(good, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<std::string> variants;
    for (std::size_t cut : {std::size_t(0), std::size_t(5), std::size_t(40), std::size_t(120), bytes.size() / 2, bytes.size() - 3})
      variants.push_back(bytes.substr(0, cut));
    std::mt19937 rng(9);
    for (int k = 0; k < 40; ++k) {
      std::string damaged = bytes;
      const std::size_t header = std::min<std::size_t>(bytes.size(), 260);
      for (int flips = 0; flips < 3; ++flips) damaged[rng() % header] = char(rng() % 256);
      variants.push_back(damaged);
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const std::string path = tempPath(std::string("bad_") + std::to_string(v) + "_" + name);
      std::ofstream(path, std::ios::binary) << variants[v];
      try {
        const PointCloud back = loadCloud(path);
        ++loaded;
        EXPECT_LE(back.size(), 10'000'000u);
      } catch (const Error&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 10);
  EXPECT_GT(errors + loaded, 80);
}

}  // namespace
}  // namespace objrec
