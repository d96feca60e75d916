// Enrolled primitives recognised by the cloud recogniser (issue 11 section 2): PCL's real stereo cloud of a mug on a
// table against an enrolled cylinder of its radius (alone, and beside view-based objects), an unrelated radius,
// rendered cans and pipes among other objects, a box and the real bunny that must not be taken for cylinders, the
// competition with view-based answers, and nothing at all when no primitive is enrolled.
#include "objrec/cloud_io.hpp"
#include "objrec/cylinder_fit.hpp"
#include "objrec/model_db.hpp"
#include "objrec/recognizer.hpp"
#include "primitives.hpp"
#include "synthetic.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace objrec {
namespace {

const std::string kData = OBJREC_SHARED_DATA;
const std::string kMug = kData + "/pcl/table_scene_mug_stereo_textured.pcd";
const double kMugRadius = 0.0386;  // README "Stereo cylinder pose": the fits of this cloud give 38.62-38.65 mm
// The axis that the stereo cylinder fits give on this cloud (README "Stereo cylinder pose"), sensor frame.
const Eigen::Vector3d kMugAxis = Eigen::Vector3d(-0.031, 0.824, 0.566).normalized();

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 / M_PI;
}

std::shared_ptr<const ModelLibrary> libraryOf(std::vector<NamedPrimitive> primitives, const Config& c,
                                              std::vector<ModelViewData> views = {}) {
  return ModelLibrary::build(std::move(views), c.recognition, 1, nullptr, std::move(primitives));
}

RequestOptions mugCrop() {
  RequestOptions o;
  o.crop_box = Aabb{Eigen::Vector3f(-1, -1, 0), Eigen::Vector3f(1, 1, 1.5f)};  // PCL tutorial's z in (0, 1.5] m
  return o;
}

const ClusterResult* recognised(const RecognitionOutput& out, const std::string& object) {
  for (const auto& r : out.clusters)
    if (r.valid && r.object == object) return &r;
  return nullptr;
}

// One line per cluster, for failure messages.
std::string summary(const RecognitionOutput& out) {
  std::string s;
  char line[400];
  for (const auto& r : out.clusters) {
    std::snprintf(line, sizeof line, "\n  %zu pts: %s (best %s) fit %.3f cov %.3f score %.3f r %.4f len %.3f: %s",
                  r.cluster_size, r.object.c_str(), r.best_candidate.c_str(), r.fitness, r.coverage, r.score,
                  r.primitive.radius, r.primitive.visible_length, r.reason.c_str());
    s += line;
    for (const auto& k : r.candidates) {
      std::snprintf(line, sizeof line, "\n      cand %s fit %.3f cov %.3f score %.3f %s", k.object.c_str(), k.fitness,
                    k.coverage, k.score, k.primitive.shape.c_str());
      s += line;
    }
  }
  return s;
}

int validCount(const RecognitionOutput& out) {
  int n = 0;
  for (const auto& r : out.clusters) n += r.valid ? 1 : 0;
  return n;
}

TEST(PrimitiveRealMug, AnEnrolledCylinderOfItsRadiusIsFoundWithItsAxis) {
  ASSERT_TRUE(std::filesystem::exists(kMug)) << kMug;
  Config c;
  const Recognizer rec(c.recognition, libraryOf({{"mug", Primitive::cylinder(kMugRadius)}}, c));
  const RecognitionOutput out = rec.recognize(loadCloud(kMug), mugCrop());
  const ClusterResult* mug = recognised(out, "mug");
  ASSERT_NE(mug, nullptr) << out.clusters.size() << " clusters, first: "
                          << (out.clusters.empty() ? "" : out.clusters[0].reason);
  EXPECT_EQ(validCount(out), 1);
  EXPECT_EQ(mug->primitive.shape, "cylinder");
  EXPECT_NEAR(mug->primitive.radius, kMugRadius, 0.0015);
  EXPECT_DOUBLE_EQ(mug->primitive.enrolled_radius, kMugRadius);
  const Eigen::Vector3d z = mug->T_sensor_object.linear().col(2);
  EXPECT_LT(angleDeg(z, kMugAxis), 3.0) << z.transpose();
  EXPECT_GT(z.dot(mug->T_sensor_object.translation()), 0) << "z points away from the sensor";
  // The origin is on the axis, in the middle of the visible segment: near the cluster's centroid, about a radius
  // behind the visible surface.
  EXPECT_LT((mug->T_sensor_object.translation() - mug->cluster_centroid.cast<double>()).norm(), 0.06);
  EXPECT_GT(mug->primitive.visible_length, 0.05);
  EXPECT_LT(mug->primitive.visible_length, 0.15);
  EXPECT_GE(mug->fitness, c.recognition.primitives.min_fitness);
  EXPECT_GT(mug->coverage, 0.3);
  EXPECT_GE(mug->score, c.recognition.primitives.accept_threshold);
  EXPECT_EQ(mug->view_id, 0);
  ASSERT_FALSE(mug->candidates.empty());
  EXPECT_EQ(mug->candidates.front().object, "mug");
  EXPECT_GT(mug->timings.primitives_ms, 0);
  EXPECT_NEAR(mug->evidence.explained + mug->evidence.occluded + mug->evidence.contradicted + mug->evidence.unobserved,
              1.0, 1e-6);
}

TEST(PrimitiveRealMug, AnUnrelatedRadiusGivesUnknown) {
  Config c;
  for (double r : {0.10, 0.025}) {
    const Recognizer rec(c.recognition, libraryOf({{"pipe", Primitive::cylinder(r)}}, c));
    const RecognitionOutput out = rec.recognize(loadCloud(kMug), mugCrop());
    ASSERT_FALSE(out.clusters.empty());
    EXPECT_EQ(validCount(out), 0) << "radius " << r;
  }
}

TEST(PrimitiveRealMug, AnEnrolledLengthShorterThanTheMugRejectsIt) {
  Config c;
  const Recognizer rec(c.recognition, libraryOf({{"mug", Primitive::cylinder(kMugRadius, 0.03)}}, c));
  const RecognitionOutput out = rec.recognize(loadCloud(kMug), mugCrop());
  EXPECT_EQ(validCount(out), 0);
}

// Beside view-based objects that are not mugs the cylinder is the answer; beside a view-based mug (the demo's), the
// view model wins: it explains the handle too (fitness 0.95 against the cylinder's 0.81), and the cylinder, with
// its radius-checked pose, is a candidate behind it.
TEST(PrimitiveRealMug, TheCylinderIsFoundBesideViewBasedObjects) {
  Config c;
  std::vector<ModelViewData> views;
  for (const std::string shape : {"cereal_box", "bottle", "hammer", "drill", "spray_bottle"}) {
    auto v = testing::renderViews(shape, 6, c.recognition, c.enrolment, std::int64_t(views.size()) + 1);
    views.insert(views.end(), v.begin(), v.end());
  }
  {
    const Recognizer rec(c.recognition, libraryOf({{"real_mug", Primitive::cylinder(kMugRadius)}}, c, views));
    const RecognitionOutput out = rec.recognize(loadCloud(kMug), mugCrop());
    const ClusterResult* mug = recognised(out, "real_mug");
    ASSERT_NE(mug, nullptr) << summary(out);
    EXPECT_EQ(validCount(out), 1) << summary(out);
    EXPECT_LT(angleDeg(mug->T_sensor_object.linear().col(2), kMugAxis), 3.0);
    EXPECT_NEAR(mug->primitive.radius, kMugRadius, 0.0015);
    EXPECT_GT(mug->candidates.size(), 1u) << "the view-based objects were scored too";
    EXPECT_GT(mug->shortlist_size, 0);
  }
  auto mugs = testing::renderViews("mug", 6, c.recognition, c.enrolment, std::int64_t(views.size()) + 1);
  views.insert(views.end(), mugs.begin(), mugs.end());
  const Recognizer rec(c.recognition, libraryOf({{"real_mug", Primitive::cylinder(kMugRadius)}}, c, views));
  const RecognitionOutput out = rec.recognize(loadCloud(kMug), mugCrop());
  const ClusterResult* mug = recognised(out, "mug");
  ASSERT_NE(mug, nullptr) << summary(out);
  EXPECT_EQ(validCount(out), 1) << summary(out);
  EXPECT_TRUE(mug->primitive.shape.empty());
  const CandidateScore* cylinder = nullptr;
  for (const auto& k : mug->candidates)
    if (k.object == "real_mug") cylinder = &k;
  ASSERT_NE(cylinder, nullptr) << summary(out);
  EXPECT_LT(cylinder->fitness, mug->fitness + c.recognition.primitives.view_margin);
  EXPECT_LT(angleDeg(cylinder->T_sensor_object.linear().col(2), kMugAxis), 3.0);
  EXPECT_NEAR(cylinder->primitive.radius, kMugRadius, 0.0015);
}

// A rendered drinks can (r 33 mm), a cereal box and a mug (r 41 mm) in one scene: only the can is the cylinder.
TEST(PrimitiveGenerated, ARenderedCanAmongOtherObjectsIsTheEnrolledCylinder) {
  Config c;
  PointCloud scene;
  const std::vector<std::pair<std::string, Eigen::Vector3f>> placed{
      {"can", {-0.25f, 0.f, 0.8f}}, {"cereal_box", {0.05f, 0.f, 0.9f}}, {"mug", {0.3f, 0.f, 0.8f}}};
  std::map<std::string, Eigen::Vector3f> truth_axis;
  for (const auto& [shape, at] : placed) {
    Eigen::Isometry3f T = testing::cameraAt(40.f, 25.f, 0.8f);
    T.translation() = at;
    const PointCloud q = testing::renderQuery(shape, T, "stereo", 5);
    scene.points.insert(scene.points.end(), q.points.begin(), q.points.end());
    truth_axis[shape] = T.linear().col(2);
  }
  scene.width = std::uint32_t(scene.points.size());
  const Recognizer rec(c.recognition, libraryOf({{"tin", Primitive::cylinder(0.033, 0.12)}}, c));
  const RecognitionOutput out = rec.recognize(scene);
  ASSERT_GE(out.clusters.size(), 3u);
  const ClusterResult* tin = recognised(out, "tin");
  ASSERT_NE(tin, nullptr);
  EXPECT_EQ(validCount(out), 1);
  EXPECT_LT(tin->cluster_centroid.x(), -0.15f) << "the can is on the left";
  EXPECT_LT(angleDeg(tin->T_sensor_object.linear().col(2), truth_axis["can"].cast<double>()), 3.0);
  EXPECT_NEAR(tin->primitive.radius, 0.033, 0.002);
}

// makeSyntheticCylinder's stereo pipe (r 50 mm at 1.2 m) beside a rendered box: the pipe's pose against the truth.
TEST(PrimitiveGenerated, AStereoPipeIsFoundAtItsTruePose) {
  Config c;
  SyntheticCylinderParams sp;
  sp.radius_min = sp.radius_max = 0.05;
  sp.distance_min = sp.distance_max = 1.2;
  sp.outlier_share = 0;
  int found = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    const SyntheticCylinderCloud pipe = makeSyntheticCylinder(sp, seed);
    PointCloud scene;
    scene.points = pipe.points;
    Eigen::Isometry3f T = testing::cameraAt(30.f, 20.f, 1.f);
    T.translation() = pipe.truth.point.cast<float>() + Eigen::Vector3f(0.45f, 0.f, 0.f);
    const PointCloud box = testing::renderQuery("cereal_box", T, "stereo", seed);
    scene.points.insert(scene.points.end(), box.points.begin(), box.points.end());
    scene.width = std::uint32_t(scene.points.size());
    const Recognizer rec(c.recognition, libraryOf({{"pipe", Primitive::cylinder(0.05)}}, c));
    const RecognitionOutput out = rec.recognize(scene);
    const ClusterResult* r = recognised(out, "pipe");
    if (!r) {
      ADD_FAILURE() << "seed " << seed << summary(out);
      continue;
    }
    ++found;
    EXPECT_EQ(validCount(out), 1) << "seed " << seed << summary(out);
    EXPECT_LT(angleDeg(r->T_sensor_object.linear().col(2), pipe.truth.direction), 2.0) << "seed " << seed;
    EXPECT_NEAR(r->primitive.radius, 0.05, 0.002) << "seed " << seed;
    // The origin is on the true axis (the segment's middle along it depends on what is visible).
    Cylinder truth = pipe.truth;
    truth.radius = 0;
    EXPECT_LT(euclideanDistance(truth, r->T_sensor_object.translation()), 0.005) << "seed " << seed;
  }
  EXPECT_EQ(found, 3);
}

TEST(PrimitiveNegative, ABoxAndTheRealBunnyAreNotCylinders) {
  Config c;
  // A cylinder as wide as the box's short side and as the bunny's body.
  for (double r : {0.03, 0.04, 0.05}) {
    const Recognizer rec(c.recognition, libraryOf({{"pipe", Primitive::cylinder(r)}}, c));
    for (const std::string shape : {"cereal_box", "book", "cube"}) {
      const RecognitionOutput out = rec.recognize(testing::renderQuery(shape, testing::cameraAt(35.f, 30.f, 0.8f)));
      EXPECT_EQ(validCount(out), 0) << shape << " r " << r << ": " << (out.clusters.empty() ? "" : out.clusters[0].reason);
    }
    const RecognitionOutput bunny = rec.recognize(loadCloud(kData + "/pcl/bunny.pcd"));
    ASSERT_FALSE(bunny.clusters.empty());
    EXPECT_EQ(validCount(bunny), 0) << "bunny r " << r << ": " << bunny.clusters[0].reason;
  }
}

TEST(PrimitiveNone, NoEnrolledPrimitiveCostsNothingAndChangesNothing) {
  Config c;
  const auto views = testing::renderViews("mug", 6, c.recognition, c.enrolment, 1);
  const Recognizer plain(c.recognition, ModelLibrary::build(views, c.recognition, 1));
  Config off = c;
  off.recognition.primitives.enabled = false;
  const Recognizer disabled(off.recognition, libraryOf({{"pipe", Primitive::cylinder(0.041)}}, off, views));
  const PointCloud q = testing::renderQuery("mug", testing::cameraAt(60.f, 30.f, 0.75f));
  for (const Recognizer* rec : {&plain, &disabled}) {
    const RecognitionOutput out = rec->recognize(q);
    ASSERT_EQ(out.clusters.size(), 1u);
    EXPECT_EQ(out.clusters[0].timings.primitives_ms, 0.0);
    EXPECT_EQ(out.timings.primitives_ms, 0.0);
    EXPECT_TRUE(out.clusters[0].primitive.shape.empty());
    for (const auto& k : out.clusters[0].candidates) EXPECT_TRUE(k.primitive.shape.empty());
    EXPECT_TRUE(out.clusters[0].valid);
    EXPECT_EQ(out.clusters[0].object, "mug");
  }
}

TEST(PrimitiveCompete, AViewBasedAnswerWinsUnlessThePrimitiveExplainsClearlyMore) {
  PrimitiveParams p;  // view_margin 0.1
  auto view = [] {
    ClusterResult r;
    r.valid = true;
    r.object = r.best_candidate = "can_model";
    r.fitness = 0.85;
    r.view_id = 7;
    CandidateScore k;
    k.object = "can_model";
    r.candidates.push_back(k);
    return r;
  };
  auto answer = [](double fitness, bool accepted) {
    pipeline::PrimitiveAnswer a;
    a.accepted = accepted;
    a.reason = accepted ? "" : "cylinder 'pipe': fitness below";
    a.candidate.object = "pipe";
    a.candidate.fitness = fitness;
    a.candidate.primitive.shape = "cylinder";
    return a;
  };
  ClusterResult r = view();
  EXPECT_FALSE(pipeline::competeWithViews(r, answer(0.9, true), p));  // 0.05 more: the view stays
  EXPECT_EQ(r.object, "can_model");
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_EQ(r.candidates[1].object, "pipe");
  r = view();
  EXPECT_TRUE(pipeline::competeWithViews(r, answer(0.96, true), p));  // 0.11 more: the primitive
  EXPECT_EQ(r.object, "pipe");
  EXPECT_EQ(r.view_id, 0);
  EXPECT_EQ(r.primitive.shape, "cylinder");
  EXPECT_EQ(r.candidates.front().object, "pipe");
  r = view();
  r.valid = false;
  r.object = kUnknownObject;
  EXPECT_TRUE(pipeline::competeWithViews(r, answer(0.8, true), p));  // a rejected view: the accepted primitive
  EXPECT_EQ(r.object, "pipe");
  r = view();
  EXPECT_FALSE(pipeline::competeWithViews(r, answer(0.99, false), p));  // a rejected primitive never wins
  EXPECT_EQ(r.object, "can_model");
  ClusterResult none;  // no view-based candidate: the primitive's measures and reason, still unknown
  none.reason = "the model database holds no views";
  EXPECT_FALSE(pipeline::competeWithViews(none, answer(0.5, false), p));
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.object, kUnknownObject);
  EXPECT_EQ(none.best_candidate, "pipe");
  EXPECT_EQ(none.reason, "cylinder 'pipe': fitness below");
}

TEST(PrimitiveCatalogue, TheToolsLibraryHoldsTheDatabasesPrimitivesAndARequestMayNameThem) {
  const std::string path = ::testing::TempDir() + "/primitive_catalogue.db";
  std::filesystem::remove(path);
  {
    ModelDatabase db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
    db.addPrimitive("mug", Primitive::cylinder(kMugRadius));
    db.addPrimitive("crate", Primitive::box(0.4, 0.3, 0.2));
  }
  Config c;
  const auto library = loadModelLibrary(path, c.recognition);
  ASSERT_EQ(library->primitives().size(), 2u);
  EXPECT_EQ(library->primitives()[0].object, "crate");
  ASSERT_NE(library->findPrimitive("mug"), nullptr);
  EXPECT_DOUBLE_EQ(library->findPrimitive("mug")->primitive.radius, kMugRadius);
  EXPECT_TRUE(library->views().empty());
  const Recognizer rec(c.recognition, library);
  RequestOptions o = mugCrop();
  o.candidate_objects = {"mug"};
  EXPECT_NE(recognised(rec.recognize(loadCloud(kMug), o), "mug"), nullptr);
  o.candidate_objects = {"crate"};  // boxes are not matched yet
  EXPECT_EQ(validCount(rec.recognize(loadCloud(kMug), o)), 0);
  o.candidate_objects = {"nothing"};
  EXPECT_THROW(rec.recognize(loadCloud(kMug), o), Error);
  std::filesystem::remove(path);
}

TEST(PrimitiveCatalogue, ALibraryRefusesABadPrimitive) {
  Config c;
  EXPECT_THROW(libraryOf({{"pipe", Primitive::cylinder(-0.01)}}, c), Error);
  const auto views = testing::renderViews("can", 2, c.recognition, c.enrolment, 1);
  EXPECT_THROW(libraryOf({{"can", Primitive::cylinder(0.033)}}, c, views), Error);  // also a view-based object
}

}  // namespace
}  // namespace objrec
