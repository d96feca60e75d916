// Mesh readers on tiny hand-written files, and normalization to household size.
#include "objrec/datagen/mesh_io.hpp"
#include "objrec/error.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

namespace objrec::datagen {
namespace {

using test::TempDir;
using test::writeFile;

TEST(datagenMeshIo, ReadsOffWithCommentsQuadsAndColours) {
  TempDir dir("off");
  // A unit square pyramid: one quad base (split into 2 triangles) and 4 triangles, with comments, a blank line,
  // counts on their own line and a per-face colour as COFF-style files have.
  writeFile(dir / "pyr.off",
            "OFF\n# a comment\n5 5 0\n\n"
            "0 0 0\n1 0 0\n1 1 0\n0 1 0 # inline comment\n0.5 0.5 1\n"
            "4 0 3 2 1 255 0 0\n3 0 1 4\n3 1 2 4\n3 2 3 4\n3 3 0 4\n");
  const Mesh m = loadOff(dir / "pyr.off");
  ASSERT_EQ(m.vertices.size(), 5u);
  ASSERT_EQ(m.triangles.size(), 6u);
  EXPECT_EQ(m.triangles[0], Eigen::Vector3i(0, 3, 2));
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(0, 2, 1));
  EXPECT_FLOAT_EQ(m.vertices[4].z(), 1.f);
  EXPECT_NEAR(meshArea(m), 1.0 + 4 * 0.5 * std::sqrt(1.25), 1e-5);
}

TEST(datagenMeshIo, ReadsOffWithCountsOnHeaderLine) {
  TempDir dir("off2");
  writeFile(dir / "t.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(loadOff(dir / "t.off").triangles.size(), 1u);
}

TEST(datagenMeshIo, RejectsMalformedOff) {
  TempDir dir("offbad");
  writeFile(dir / "short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  writeFile(dir / "index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  try {
    loadOff(dir / "short.off");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("short.off"), std::string::npos);
  }
  EXPECT_THROW(loadOff(dir / "index.off"), Error);
  try {
    loadOff(dir / "missing.off");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NotFound);
  }
}

TEST(datagenMeshIo, ReadsAsciiStl) {
  TempDir dir("stl");
  writeFile(dir / "a.stl",
            "solid test\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 2 0 0\n   vertex 0 2 0\n"
            "  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 2 0 0\n   vertex 2 2 0\n"
            "   vertex 0 2 0\n  endloop\n endfacet\nendsolid test\n");
  const Mesh m = loadStl(dir / "a.stl");
  EXPECT_EQ(m.triangles.size(), 2u);
  EXPECT_NEAR(meshArea(m), 4.0, 1e-6);
}

TEST(datagenMeshIo, ReadsBinaryStlEvenWhenItsHeaderSaysSolid) {
  TempDir dir("stlbin");
  std::string data(80, ' ');
  std::memcpy(data.data(), "solid but binary", 16);  // a common exporter quirk
  const std::uint32_t n = 1;
  data.append(reinterpret_cast<const char*>(&n), 4);
  const float rec[12] = {0, 0, 1, 0, 0, 0, 3, 0, 0, 0, 4, 0};
  data.append(reinterpret_cast<const char*>(rec), sizeof rec);
  data.append(2, '\0');
  writeFile(dir / "b.stl", data);
  const Mesh m = loadMesh(dir / "b.stl");
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_NEAR(meshArea(m), 6.0, 1e-6);
  EXPECT_FLOAT_EQ(m.vertices[2].y(), 4.f);
}

TEST(datagenMeshIo, NormalizesToRequestedSizeAtBoxCentre) {
  TempDir dir("norm");
  writeFile(dir / "box.off", "OFF\n4 2 0\n10 20 30\n50 20 30\n50 40 30\n10 40 35\n3 0 1 2\n3 0 2 3\n");
  const Mesh m = loadMeshNormalized(dir / "box.off", 0.2f);
  const Aabb b = meshBounds(m);
  EXPECT_NEAR(b.size().maxCoeff(), 0.2f, 1e-6);
  EXPECT_NEAR(b.size().y(), 0.1f, 1e-6);
  EXPECT_LT(b.center().norm(), 1e-6);
  EXPECT_EQ(findMeshFile(dir.str(), "box"), dir / "box.off");
  EXPECT_EQ(findMeshFile(dir.str(), "nothing"), "");
  EXPECT_EQ(listMeshFiles(dir.str()), std::vector<std::string>{"box"});
  EXPECT_THROW(loadMesh(dir / "box.obj"), Error);
}

}  // namespace
}  // namespace objrec::datagen
