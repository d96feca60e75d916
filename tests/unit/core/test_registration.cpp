// Registration stages on rendered objects with known poses: Kabsch, RANSAC + ICP from scratch and ICP from
// perturbed starts (a grid of variants, as small_gicp tests its registration), and the verification scores.
#include "model_index.hpp"
#include "objrec/pose.hpp"
#include "pipeline.hpp"
#include "synthetic.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <string>

namespace objrec {
namespace {

using testing::cameraAt;
using testing::renderQuery;
using testing::renderViews;

struct Fixture {
  Config config;
  std::shared_ptr<const ModelLibrary> library;
  Fixture() {
    std::vector<ModelViewData> views;
    for (const char* shape : {"drill", "hammer", "mug"}) {
      auto v = renderViews(shape, 6, config.recognition, config.enrolment, std::int64_t(views.size()) + 1);
      views.insert(views.end(), v.begin(), v.end());
    }
    library = ModelLibrary::build(std::move(views), config.recognition, 1);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// A rendered query through the first pipeline stages: its scene, scene index and depth buffer, first cluster.
struct Described {
  pipeline::Scene scene;
  pipeline::ClusterFeatures cluster;
  std::unique_ptr<PointIndex> scene_index;
  std::unique_ptr<pipeline::DepthBuffer> depth;
};

Described describe(const PointCloud& q, const RecognitionParams& p) {
  Described d;
  d.scene = pipeline::prepareScene(q, p.preprocess, p.input);
  pipeline::addSceneNormals(d.scene, p.features);
  const auto clusters = pipeline::extractClusters(d.scene, p.preprocess, nullptr);
  EXPECT_FALSE(clusters.empty());
  d.cluster = pipeline::describeCluster(clusters.at(0), d.scene, p.features, p.ransac, 0.3f, p.scoring.noise_radius, p.shortlist.extent_trim);
  d.scene_index = std::make_unique<PointIndex>(d.scene.points);
  d.depth = std::make_unique<pipeline::DepthBuffer>(pipeline::sceneDepthFor(d.scene, d.cluster, p.scoring, p.features.voxel_size));
  return d;
}

TEST(Registration, KabschRecoversARigidTransform) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3f(0.1f, -0.2f, 0.3f);
  Points3f src, dst;
  for (int i = 0; i < 10; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(T * src.back());
  }
  const Eigen::Isometry3f found = pipeline::rigidFromPairs(src, dst);
  EXPECT_LT((found.matrix() - T.matrix()).norm(), 1e-5f);
  // Three points are enough, and a mirrored set must not produce a reflection.
  Points3f s3(src.begin(), src.begin() + 3), d3(dst.begin(), dst.begin() + 3);
  EXPECT_LT((pipeline::rigidFromPairs(s3, d3).matrix() - T.matrix()).norm(), 1e-4f);
  EXPECT_GT(pipeline::rigidFromPairs(src, src).linear().determinant(), 0.f);
}

TEST(Registration, RansacAndIcpRecoverThePoseOfAsymmetricObjects) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  int tried = 0;
  for (const char* shape : {"drill", "hammer"}) {
    for (float azimuth : {20.f, 140.f, 250.f}) {
      const Eigen::Isometry3f T_true = cameraAt(azimuth, 35.f);
      const Described d = describe(renderQuery(shape, T_true), p);
      const auto& cluster = d.cluster;
      const auto& scene_index = d.scene_index;
      const auto& depth = d.depth;
      const ObjectModel& object = *f.library->findObject(shape);
      // As the recogniser does: RANSAC against every view, the two best alignments by RANSAC's two-sided score
      // refined by ICP, the better after verification wins.
      std::vector<pipeline::Alignment> found;
      for (const auto& view : object.views)
        for (std::size_t r = 0; r < p.features.fpfh_radii.size(); ++r) {
          const auto a = pipeline::ransacAlign(cluster, r, *view, object, p.ransac, p.scoring.inlier_distance, 1000 + r);
          if (a.valid) found.push_back(a);
        }
      ASSERT_GE(found.size(), 2u) << shape << " " << azimuth;
      std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.score > b.score; });
      pipeline::Alignment refined;
      double best_score = -1;
      for (std::size_t h = 0; h < 2; ++h) {
        const auto a = pipeline::icpRefine(cluster, object, found[h], p.icp, p.icp.max_points, p.icp.max_iterations,
                                           p.scoring.inlier_distance);
        const double sc = pipeline::decisionScore(
            pipeline::verify(cluster, *scene_index, object, a.T_object_work, *depth, p.scoring, p.features.voxel_size),
            p.scoring);
        if (sc > best_score) { best_score = sc; refined = a; }
      }
      const Eigen::Isometry3d T_est = refined.T_object_work.inverse().cast<double>();
      EXPECT_LT(rotationErrorDeg(T_est.rotation(), T_true.cast<double>().rotation()), 2.0) << shape << " at " << azimuth;
      EXPECT_LT(translationError(T_est.translation(), T_true.cast<double>().translation()), 0.005) << shape << " at " << azimuth;
      ++tried;
    }
  }
  EXPECT_EQ(tried, 6);
}

TEST(Registration, IcpConvergesFromPerturbedStarts) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  const Eigen::Isometry3f T_true = cameraAt(60.f, 30.f);
  const Described d = describe(renderQuery("drill", T_true, "clean"), p);
  const auto& cluster = d.cluster;
  const ObjectModel& object = *f.library->findObject("drill");
  for (float angle_deg : {-4.f, 2.f, 4.f})
    for (int a = 0; a < 3; ++a)
      for (float shift : {-0.004f, 0.004f}) {
        const Eigen::Vector3f axis = Eigen::Vector3f::Unit(a);
        pipeline::Alignment start;
        start.valid = true;
        Eigen::Isometry3f delta = Eigen::Isometry3f::Identity();
        delta.linear() = Eigen::AngleAxisf(angle_deg * float(M_PI) / 180.f, axis).toRotationMatrix();
        delta.translation() = axis * shift;
        start.T_object_work = delta * T_true.inverse();
        const auto refined = pipeline::icpRefine(cluster, object, start, p.icp, p.icp.max_points, p.icp.max_iterations, p.scoring.inlier_distance);
        const Eigen::Isometry3d T_est = refined.T_object_work.inverse().cast<double>();
        EXPECT_LT(rotationErrorDeg(T_est.rotation(), T_true.cast<double>().rotation()), 0.5) << angle_deg << " " << shift;
        EXPECT_LT(translationError(T_est.translation(), T_true.cast<double>().translation()), 0.002) << angle_deg << " " << shift;
      }
}

TEST(Registration, VerificationSeparatesTheTruePoseFromWrongOnes) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  const Eigen::Isometry3f T_true = cameraAt(100.f, 40.f);
  const Described d = describe(renderQuery("hammer", T_true), p);
  const auto& cluster = d.cluster;
  const PointIndex& scene_index = *d.scene_index;
  const pipeline::DepthBuffer& depth = *d.depth;
  const ObjectModel& hammer = *f.library->findObject("hammer");
  const auto at = [&](const ObjectModel& o, const Eigen::Isometry3f& T_camera_object) {
    return pipeline::verify(cluster, scene_index, o, T_camera_object.inverse(), depth, p.scoring, p.features.voxel_size);
  };
  const auto right = at(hammer, T_true);
  EXPECT_GT(right.fitness, 0.95);
  EXPECT_GT(right.coverage, 0.85);
  // Shifted by 2 cm along the view ray: the seed's fitness drops, and so does coverage.
  Eigen::Isometry3f shifted = T_true;
  shifted.translation() += 0.02f * T_true.translation().normalized();
  EXPECT_LT(at(hammer, shifted).fitness, 0.5);
  // Turned half around about its own vertical axis: the head points the other way.
  Eigen::Isometry3f turned = T_true * Eigen::Isometry3f(Eigen::AngleAxisf(float(M_PI / 2), Eigen::Vector3f::UnitZ()));
  EXPECT_LT(pipeline::decisionScore(at(hammer, turned), ScoringParams{}), 0.5);
  // Another object at the same place.
  EXPECT_LT(pipeline::decisionScore(at(*f.library->findObject("mug"), T_true), ScoringParams{}), 0.5);
}

TEST(Registration, EvidenceSaysWhatTheSensorSawOfTheModel) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  const Eigen::Isometry3f T_true = cameraAt(100.f, 40.f);
  const ObjectModel& hammer = *f.library->findObject("hammer");
  const auto at = [&](const Described& d, const Eigen::Isometry3f& T_camera_object) {
    return pipeline::verify(d.cluster, *d.scene_index, hammer, T_camera_object.inverse(), *d.depth, p.scoring,
                            p.features.voxel_size).evidence;
  };
  const PointCloud whole = renderQuery("hammer", T_true);
  const Described full = describe(whole, p);
  const Evidence right = at(full, T_true);
  EXPECT_GT(right.cluster_explained, 0.95);
  EXPECT_GT(right.explained, 0.8);
  EXPECT_LT(right.contradicted, 0.05);
  EXPECT_GT(right.free_space, 0.95);
  EXPECT_GT(right.inlier_distance_m, 0.0);
  EXPECT_LT(right.residual_m, right.inlier_distance_m);
  const double shares = right.explained + right.occluded + right.contradicted + right.unobserved;
  EXPECT_NEAR(shares, 1.0, 1e-6);

  // The model 2 cm nearer the sensor than the points: the sensor saw through its surface.
  Eigen::Isometry3f nearer = T_true;
  nearer.translation() -= 0.02f * T_true.translation().normalized();
  const Evidence seen_through = at(full, nearer);
  EXPECT_GT(seen_through.contradicted, 0.5);
  EXPECT_LT(seen_through.free_space, 0.5);
  // 2 cm farther: the points hide the model's surface, which is then occluded, not contradicted.
  Eigen::Isometry3f farther = T_true;
  farther.translation() += 0.02f * T_true.translation().normalized();
  const Evidence hidden = at(full, farther);
  EXPECT_GT(hidden.occluded, 0.5);
  EXPECT_LT(hidden.contradicted, 0.2);

  // Half the cluster removed (the seed's occlusion by removal): the rest still lies on the model, the missing half
  // is surface with no return in its direction, and nothing contradicts the model.
  PointCloud half;
  half.frame_id = whole.frame_id;
  half.sensor_origin = whole.sensor_origin;
  std::vector<float> xs;
  for (const auto& q : whole.points) xs.push_back(q.x());
  std::nth_element(xs.begin(), xs.begin() + xs.size() / 2, xs.end());
  for (const auto& q : whole.points)
    if (q.x() < xs[xs.size() / 2]) half.points.push_back(q);
  half.width = std::uint32_t(half.points.size());
  const Evidence occluded = at(describe(half, p), T_true);
  EXPECT_GT(occluded.cluster_explained, 0.95);
  EXPECT_LT(occluded.explained, right.explained - 0.2);
  EXPECT_GT(occluded.unobserved, right.unobserved + 0.2);
  EXPECT_LT(occluded.contradicted, 0.05);
  // The missing half lies beyond a cut, where the remaining surface still faces the sensor: hardly any of it is
  // beyond the silhouette.
  EXPECT_LT(occluded.unobserved_silhouette, 0.25 * occluded.unobserved)
      << occluded.unobserved_silhouette << " of " << occluded.unobserved;

  // A larger object over the hammer's cluster: its surface beyond the hammer's outline is where the hammer's
  // surface had turned away from the sensor, so that is silhouette, not a cut.
  const ObjectModel& mug = *f.library->findObject("mug");
  const Evidence other = pipeline::verify(full.cluster, *full.scene_index, mug, T_true.inverse(), *full.depth, p.scoring,
                                          p.features.voxel_size).evidence;
  EXPECT_GT(other.unobserved_silhouette, 0.1);
  EXPECT_GT(other.unobserved_silhouette, 5 * occluded.unobserved_silhouette);
}

TEST(Registration, SeenFitnessLeavesOutSurfaceNoModelViewCouldHaveSeen) {
  // A mug enrolled from above only, queried from below: its outer bottom faces away from every view, so the model
  // never saw it. The seed's fitness counts it against the mug; the seen fitness leaves it out.
  Config config;
  const RecognitionParams& p = config.recognition;
  std::vector<ModelViewData> views;
  for (ModelViewData& v : renderViews("mug", 12, p, config.enrolment, 1))
    if (v.viewpoint.z() > 0.2f) views.push_back(std::move(v));
  ASSERT_GE(views.size(), 3u);
  for (ModelViewData& v : renderViews("hammer", 6, p, config.enrolment, 100)) views.push_back(std::move(v));
  const auto library = ModelLibrary::build(std::move(views), p, 1);
  const ObjectModel& mug = *library->findObject("mug");
  ASSERT_FALSE(mug.index->sights.empty());

  const Eigen::Isometry3f from_below = cameraAt(30.f, -60.f);
  const Described below = describe(renderQuery("mug", from_below), p);
  const pipeline::Verification v =
      pipeline::verify(below.cluster, *below.scene_index, mug, from_below.inverse(), *below.depth, p.scoring, p.features.voxel_size);
  EXPECT_LT(v.fitness, 0.9) << "the bottom should be missing from the model";
  EXPECT_GT(v.evidence.seen_fitness, 0.95);
  EXPECT_GT(v.evidence.seen_fitness, v.fitness + 0.05);

  // Another object over the mug's pose: its points where the mug's views saw free space still count.
  const Eigen::Isometry3f from_side = cameraAt(100.f, 40.f);
  const Described hammer = describe(renderQuery("hammer", from_side), p);
  const pipeline::Verification other =
      pipeline::verify(hammer.cluster, *hammer.scene_index, mug, from_side.inverse(), *hammer.depth, p.scoring, p.features.voxel_size);
  EXPECT_LT(other.evidence.seen_fitness, 0.7);
  EXPECT_LT(other.evidence.seen_fitness, other.fitness + 0.1);

  // Views without a viewpoint say nothing about what they saw: the seen fitness is the fitness.
  std::vector<ModelViewData> blind = renderViews("mug", 4, p, config.enrolment, 1);
  for (ModelViewData& v : blind) v.viewpoint = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  const auto blind_library = ModelLibrary::build(std::move(blind), p, 1);
  const ObjectModel& blind_mug = *blind_library->findObject("mug");
  EXPECT_TRUE(blind_mug.index->sights.empty());
  const pipeline::Verification b = pipeline::verify(below.cluster, *below.scene_index, blind_mug, from_below.inverse(),
                                                    *below.depth, p.scoring, p.features.voxel_size);
  EXPECT_DOUBLE_EQ(b.evidence.seen_fitness, b.fitness);
}

TEST(Registration, AThinWallsFarSideExplainsItsPointsToo) {
  // A spanner 6 mm thick and a cup's wall, enrolled from all round: a wall's two faces lie within the inlier
  // distance of each other, so a face's cluster point often finds its nearest model point on the far face, whose
  // normal points the other way. At the true pose those points are on the model all the same.
  Config config;
  RecognitionParams p = config.recognition;
  const auto explained = [&](const char* shape, const ObjectModel& model, const Eigen::Isometry3f& T_camera_object,
                             bool unsigned_normals) {
    p.scoring.normal_agreement_unsigned = unsigned_normals;
    const Described d = describe(renderQuery(shape, T_camera_object), p);
    return pipeline::verify(d.cluster, *d.scene_index, model, T_camera_object.inverse(), *d.depth, p.scoring,
                            p.features.voxel_size)
        .evidence.cluster_explained;
  };
  std::vector<ModelViewData> views = renderViews("wrench", 12, p, config.enrolment, 1);
  for (ModelViewData& v : renderViews("cup", 12, p, config.enrolment, 100)) views.push_back(std::move(v));
  const auto library = ModelLibrary::build(std::move(views), p, 1);
  const ObjectModel& wrench = *library->findObject("wrench");
  const ObjectModel& cup = *library->findObject("cup");
  const Eigen::Isometry3f wrench_from_below = cameraAt(200.f, -40.f), cup_from_above = cameraAt(300.f, 70.f);
  const double wrench_own_side = explained("wrench", wrench, wrench_from_below, false);
  const double wrench_both = explained("wrench", wrench, wrench_from_below, true);
  EXPECT_GT(wrench_both, wrench_own_side + 0.1);
  const double cup_own_side = explained("cup", cup, cup_from_above, false);
  const double cup_both = explained("cup", cup, cup_from_above, true);
  EXPECT_GT(cup_both, cup_own_side + 0.1);
  // Either side still has to be there: the cup's points over the spanner's pose are not explained.
  const double other = explained("cup", wrench, cup_from_above, true);
  EXPECT_LT(other, 0.3);
}

TEST(Registration, NearSymmetriesMapMuchOfTheModelOntoItself) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  const ObjectModel& mug = *f.library->findObject("mug");
  ASSERT_FALSE(mug.near_symmetries.empty());
  bool flip = false;
  for (const Eigen::Isometry3f& S : mug.near_symmetries) {
    int hit = 0, n = 0;
    for (std::size_t i = 0; i < mug.fused.size(); i += 5, ++n)
      hit += mug.index->fused->anyWithin(S * mug.fused.points[i], p.scoring.inlier_distance);
    const double overlap = double(hit) / n;
    const double turn_deg = Eigen::AngleAxisf(S.linear()).angle() * 180.0 / M_PI;
    EXPECT_GT(overlap, p.alternatives.min_overlap - 0.05) << turn_deg;
    EXPECT_LT(overlap, p.alternatives.max_overlap + 0.02) << turn_deg << ": an exact symmetry is not worth trying";
    EXPECT_GT(turn_deg, 20.0);
    flip = flip || turn_deg > 170.0;
  }
  EXPECT_TRUE(flip) << "an open mug turned upside down about its handle's axis still overlaps itself";
  AlternativeParams off = p.alternatives;
  off.enabled = false;
  EXPECT_TRUE(pipeline::nearSymmetries(mug, p.icp, off, p.scoring.inlier_distance).empty());
}

TEST(Registration, AWrongNearSymmetricTwinGivesWayToTheTruePose) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  const ObjectModel& mug = *f.library->findObject("mug");
  const Eigen::Isometry3f T_true = cameraAt(30.f, 45.f);  // the handle and the inside in sight: no ambiguity
  const Described d = describe(renderQuery("mug", T_true), p);
  const auto refined = [&](const Eigen::Isometry3f& T_object_work) {
    pipeline::Alignment start;
    start.valid = true;
    start.T_object_work = T_object_work;
    StageTimings unused;  // not bestTwin's: those are checked below
    return pipeline::refineAndScore(d.cluster, *d.scene_index, *d.depth, mug, start, p, p.icp.max_points,
                                    p.icp.max_iterations, unused);
  };
  const auto error_deg = [&](const pipeline::ScoredPose& s) {
    return rotationErrorDeg(s.alignment.T_object_work.inverse().rotation().cast<double>(), T_true.rotation().cast<double>());
  };
  StageTimings timings;
  const pipeline::ScoredPose truth = refined(T_true.inverse());
  ASSERT_LT(error_deg(truth), 3.0);
  EXPECT_FALSE(pipeline::bestTwin(d.cluster, *d.scene_index, *d.depth, mug, truth, p, timings))
      << "no twin of the true pose scores higher";
  int flips = 0;
  for (const Eigen::Isometry3f& S : mug.near_symmetries) {
    if (Eigen::AngleAxisf(S.linear()).angle() < 170.f * float(M_PI) / 180.f) continue;  // flips are their own inverse
    const pipeline::ScoredPose wrong = refined(S * truth.alignment.T_object_work);
    if (error_deg(wrong) < 10.0) continue;  // the ICP slid back to the truth
    ++flips;
    const auto twin = pipeline::bestTwin(d.cluster, *d.scene_index, *d.depth, mug, wrong, p, timings);
    ASSERT_TRUE(twin) << "the upside-down twin (score " << wrong.score << ") is not replaced";
    EXPECT_LT(error_deg(*twin), 3.0);
    EXPECT_GT(twin->score, wrong.score + p.alternatives.margin);
  }
  EXPECT_GE(flips, 1);
  EXPECT_GT(timings.icp_ms, 0.0);
  EXPECT_GT(timings.verify_ms, 0.0);
}

TEST(Registration, AMugNearlyRevolvesAboutItsBodysAxisAndAHammerDoesNot) {
  const Fixture& f = fixture();
  const ObjectModel& mug = *f.library->findObject("mug");
  ASSERT_TRUE(mug.near_revolution) << "every turn about the body's axis keeps all but the handle";
  EXPECT_GT(std::abs(mug.near_revolution->direction.z()), 0.99f) << mug.near_revolution->direction.transpose();
  // The shape is centred on its bounding box, handle included, so the body's axis lies on the side away from
  // the handle (-x), by about half the handle's reach.
  EXPECT_LT(mug.near_revolution->point.x(), -0.01f);
  EXPECT_NEAR(mug.near_revolution->point.y(), 0.f, 0.005f);
  // The hammer has near-symmetries (its handle is a cylinder), but no turn keeps most of it at every angle.
  const ObjectModel& hammer = *f.library->findObject("hammer");
  EXPECT_FALSE(hammer.near_symmetries.empty());
  EXPECT_FALSE(hammer.near_revolution);
  EXPECT_FALSE(f.library->findObject("drill")->near_revolution);
}

TEST(Registration, AHiddenHandleIsPlacedInTheMiddleOfTheTurnsThatFit) {
  const Fixture& f = fixture();
  const RecognitionParams& p = f.config.recognition;
  const ObjectModel& mug = *f.library->findObject("mug");
  ASSERT_TRUE(mug.near_revolution);
  const auto turned = [&](const Eigen::Isometry3f& T_object_work, float deg) {
    const Eigen::Isometry3d R = rotationAbout(mug.near_revolution->direction.cast<double>(), deg * M_PI / 180.0,
                                              mug.near_revolution->point.cast<double>());
    return Eigen::Isometry3f(R.cast<float>()) * T_object_work;
  };
  StageTimings timings;  // middleOfEqualTurns' only
  const auto scored = [&](const Described& d, const Eigen::Isometry3f& T_object_work) {
    pipeline::Alignment start;
    start.valid = true;
    start.T_object_work = T_object_work;
    StageTimings unused;
    return pipeline::refineAndScore(d.cluster, *d.scene_index, *d.depth, mug, start, p, 0, 0, unused);
  };
  const auto error_deg = [](const pipeline::ScoredPose& s, const Eigen::Isometry3f& T_true) {
    return rotationErrorDeg(s.alignment.T_object_work.inverse().rotation().cast<double>(), T_true.rotation().cast<double>());
  };
  {
    // Seen from the side opposite the handle: the handle may be anywhere within about 30 degrees of the back.
    const Eigen::Isometry3f T_true = cameraAt(180.f, 5.f);
    const Described d = describe(renderQuery("mug", T_true), p);
    const pipeline::ScoredPose truth = scored(d, T_true.inverse());
    for (float start_deg : {-25.f, 25.f}) {
      const pipeline::ScoredPose edge = scored(d, turned(T_true.inverse(), start_deg));
      EXPECT_NEAR(edge.score, truth.score, 0.01) << start_deg << ": the view does not tell these turns apart";
      EXPECT_GT(error_deg(edge, T_true), 20.0);
      const auto middle = pipeline::middleOfEqualTurns(d.cluster, *d.scene_index, *d.depth, mug, edge, p, timings);
      ASSERT_TRUE(middle) << start_deg;
      EXPECT_LT(error_deg(*middle, T_true), 12.0) << start_deg << ", score " << middle->score;
      EXPECT_GE(middle->score, edge.score - p.alternatives.sweep_tolerance) << start_deg;
    }
  }
  {
    // With the handle in sight there is one turn that fits: the true pose stays where it is.
    const Eigen::Isometry3f T_true = cameraAt(30.f, 45.f);
    const Described d = describe(renderQuery("mug", T_true), p);
    const pipeline::ScoredPose truth = scored(d, T_true.inverse());
    EXPECT_FALSE(pipeline::middleOfEqualTurns(d.cluster, *d.scene_index, *d.depth, mug, truth, p, timings));
  }
  RecognitionParams off = p;
  off.alternatives.sweep_step_deg = 0;
  const Described d = describe(renderQuery("mug", cameraAt(180.f, 5.f)), p);
  EXPECT_FALSE(pipeline::middleOfEqualTurns(d.cluster, *d.scene_index, *d.depth, mug,
                                            scored(d, turned(cameraAt(180.f, 5.f).inverse(), 25.f)), off, timings));
  EXPECT_GT(timings.verify_ms, 0.0);
}

TEST(Registration, ProximityGridRespectsDistanceAndNormals) {
  Points3f pts, normals;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      pts.emplace_back(i * 0.003f, j * 0.003f, 0.f);
      normals.emplace_back(0.f, 0.f, 1.f);
    }
  const ProximityGrid grid(pts, normals, 0.008f);
  const Eigen::Vector3f up(0, 0, 1);
  EXPECT_TRUE(grid.near({0.03f, 0.03f, 0.004f}, up));
  EXPECT_FALSE(grid.near({0.03f, 0.03f, 0.004f}, -up));   // inside-out
  EXPECT_FALSE(grid.near({0.03f, 0.03f, 0.03f}, up));     // too far
  EXPECT_FALSE(grid.near({1.f, 1.f, 1.f}, up));           // outside the grid
}

TEST(Registration, DepthBufferKeepsTheNearestRange) {
  pipeline::DepthBuffer buffer(Eigen::Isometry3f::Identity(), 0.01f);
  buffer.insert({0.f, 0.f, 1.f});
  buffer.insert({0.f, 0.f, 0.8f});
  std::int64_t cell;
  float range;
  ASSERT_TRUE(buffer.locate({0.001f, 0.001f, 2.f}, cell, range));
  EXPECT_NEAR(range, 2.f, 1e-5f);
  EXPECT_NEAR(buffer.depth(cell), 0.8f, 1e-6f);
  ASSERT_TRUE(buffer.locate({0.5f, 0.f, 1.f}, cell, range));
  EXPECT_TRUE(std::isinf(buffer.depth(cell)));
  EXPECT_FALSE(buffer.locate({0.f, 0.f, -1.f}, cell, range));  // behind the sensor
}

// FLANN's forest behind FeatureIndex: the same rows give the same answers on every build, and with enough checks
// it finds most of the exact nearest rows (the shortlist's votes rely on both).
TEST(Registration, ApproximateFeatureSearchIsRepeatableAndFindsMostExactNeighbours) {
  std::mt19937 rng(11);
  std::gamma_distribution<float> g(0.5f, 1.f);  // skewed, like FPFH bins
  const int dim = 33, rows = 4000, queries = 200, k = 8;
  std::vector<float> data(std::size_t(rows * dim)), q(std::size_t(queries * dim));
  for (float& x : data) x = g(rng);
  for (float& x : q) x = g(rng);
  FeatureSearch approx;
  approx.approximate = true;
  approx.checks = 256;
  const FeatureIndex exact(data, dim), a(data, dim, approx), b(data, dim, approx);
  std::vector<std::uint32_t> ie(k), ia(k), ib(k);
  std::vector<float> de(k), da(k), db(k);
  int found = 0;
  for (int i = 0; i < queries; ++i) {
    const float* row = q.data() + std::size_t(i * dim);
    ASSERT_EQ(exact.knn(row, k, ie.data(), de.data()), k);
    ASSERT_EQ(a.knn(row, k, ia.data(), da.data()), k);
    ASSERT_EQ(b.knn(row, k, ib.data(), db.data()), k);
    EXPECT_EQ(ia, ib) << "query " << i;
    for (int j = 1; j < k; ++j) EXPECT_LE(da[std::size_t(j - 1)], da[std::size_t(j)]);  // nearest first
    for (std::uint32_t x : ie) found += std::count(ia.begin(), ia.end(), x) > 0 ? 1 : 0;
  }
  EXPECT_GT(double(found) / double(queries * k), 0.5);
}

// The exact descriptor search scans the rows (AVX2 or SSE): it must answer exactly as the k-d tree does (same
// rows, same distances, nearest first), also for k above the row count and for a row count that is not a multiple
// of the scan's block.
TEST(Registration, ExactFeatureScanAnswersAsTheKdTree) {
  std::mt19937 rng(12);
  std::gamma_distribution<float> g(0.5f, 1.f);
  const int dim = 33, queries = 102;  // not a multiple of the batch scan's 4
  for (const int rows : {1, 7, 32, 40, 590, 1003}) {  // 4, 5, 74 blocks of 8: the AVX2 scan runs four at once
    std::vector<float> data(std::size_t(rows * dim)), q(std::size_t(queries * dim));
    for (float& x : data) x = g(rng);
    for (float& x : q) x = g(rng);
    FeatureSearch by_tree, by_sse;
    by_tree.scan = false;
    by_sse.avx2 = false;
    const FeatureIndex scan(data, dim), sse(data, dim, by_sse), tree(data, dim, by_tree);
    for (const int k : {1, 3, 8}) {
      std::vector<std::uint32_t> is(static_cast<std::size_t>(k)), ie(static_cast<std::size_t>(k)),
          it(static_cast<std::size_t>(k));
      std::vector<float> ds(static_cast<std::size_t>(k)), de(static_cast<std::size_t>(k)), dt(static_cast<std::size_t>(k));
      for (int i = 0; i < queries; ++i) {
        const float* row = q.data() + std::size_t(i * dim);
        const int ns = scan.knn(row, k, is.data(), ds.data()), nt = tree.knn(row, k, it.data(), dt.data());
        ASSERT_EQ(ns, std::min(k, rows));
        ASSERT_EQ(ns, nt);
        ASSERT_EQ(sse.knn(row, k, ie.data(), de.data()), nt);
        EXPECT_EQ(ie, is);
        EXPECT_EQ(de, ds);
        for (int j = 0; j < ns; ++j) {
          EXPECT_EQ(is[std::size_t(j)], it[std::size_t(j)]) << rows << " rows, k " << k << ", query " << i;
          EXPECT_EQ(ds[std::size_t(j)], dt[std::size_t(j)]);
        }
      }
      // All queries at once (four at a time by the AVX2 scan), by each index: the answers of one query at a time.
      for (const FeatureIndex* index : {&scan, &sse, &tree}) {
        const std::size_t kk = std::size_t(k);
        std::vector<std::uint32_t> bi(queries * kk);
        std::vector<float> bd(queries * kk);
        std::vector<int> found(queries);
        index->knn(q.data(), queries, k, bi.data(), bd.data(), found.data());
        for (int i = 0; i < queries; ++i) {
          const int n1 = index->knn(q.data() + std::size_t(i * dim), k, is.data(), ds.data());
          ASSERT_EQ(found[std::size_t(i)], n1);
          for (int j = 0; j < n1; ++j) {
            EXPECT_EQ(bi[std::size_t(i) * kk + std::size_t(j)], is[std::size_t(j)]) << rows << " rows, k " << k << ", query " << i;
            EXPECT_EQ(bd[std::size_t(i) * kk + std::size_t(j)], ds[std::size_t(j)]);
          }
        }
      }
    }
  }
}

// The bounded nearest-point search: the same point and distance as the unbounded one when that is within the
// radius (inclusive), nothing otherwise.
TEST(Registration, NearestWithinARadiusIsTheNearestPointOrNothing) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  Points3f pts(3000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  const PointIndex index(pts);
  int inside = 0, outside = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3f q(2.f * u(rng), 2.f * u(rng), 2.f * u(rng));
    std::uint32_t m, mw;
    float d2, d2w;
    ASSERT_TRUE(index.nearest(q, m, d2));
    const float radius = 0.01f;
    if (index.nearestWithin(q, radius, mw, d2w)) {
      ++inside;
      EXPECT_EQ(mw, m);
      EXPECT_EQ(d2w, d2);
    } else {
      ++outside;
      EXPECT_GT(d2, radius * radius);
    }
  }
  EXPECT_GT(inside, 100);
  EXPECT_GT(outside, 100);
  // A point exactly at the radius counts as within; an empty index has nothing.
  std::uint32_t m = 0;
  float d2 = 0;
  EXPECT_TRUE(PointIndex(Points3f{{0.5f, 0.f, 0.f}}).nearestWithin({0, 0, 0}, 0.5f, m, d2));
  EXPECT_EQ(d2, 0.25f);
  EXPECT_FALSE(PointIndex(Points3f{{0.5f, 0.f, 0.f}}).nearestWithin({0, 0, 0}, 0.49f, m, d2));
  EXPECT_FALSE(PointIndex(Points3f{}).nearestWithin({0, 0, 0}, 1.f, m, d2));
}

// The search that stops at the first point within a smaller distance: the nearest point when that is farther,
// otherwise a point within it; anyWithin agrees with nearestWithin. Points on a 2 mm grid make exact ties common.
TEST(Registration, NearestWithinUntilAnswersBothRadiiAsTheFullSearch) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::uniform_int_distribution<int> g(-50, 50);
  Points3f pts(4000);
  for (std::size_t i = 0; i < pts.size(); ++i)
    pts[i] = i % 2 ? Eigen::Vector3f(u(rng), u(rng), u(rng)) : Eigen::Vector3f(0.002f * Eigen::Vector3f(g(rng), g(rng), g(rng)));
  const PointIndex index(pts);
  const float radius = 0.006f, stop2 = 0.003f * 0.003f;
  int stopped = 0, nearest = 0, none = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3f q = i % 3 ? Eigen::Vector3f(u(rng), u(rng), u(rng))
                                    : Eigen::Vector3f(0.001f * Eigen::Vector3f(g(rng), g(rng), g(rng)));
    std::uint32_t m, mu;
    float d2, d2u;
    const bool within = index.nearestWithin(q, radius, m, d2);
    ASSERT_EQ(index.nearestWithinUntil(q, radius, stop2, mu, d2u), within);
    EXPECT_EQ(index.anyWithin(q, radius), within);
    if (!within) {
      ++none;
      continue;
    }
    EXPECT_FLOAT_EQ((pts[mu] - q).squaredNorm(), d2u);
    if (d2 <= stop2) {
      ++stopped;
      EXPECT_LE(d2u, stop2);  // some point within the smaller distance, not necessarily the nearest
    } else {
      ++nearest;
      EXPECT_EQ(mu, m);
      EXPECT_EQ(d2u, d2);
    }
  }
  EXPECT_GT(stopped, 100);
  EXPECT_GT(nearest, 100);
  EXPECT_GT(none, 100);
}

// A hint only bounds the search: the same point and distance as without it, whatever the hint (near, far, out of
// range, none), also where points on a grid are equally distant; with a hint, anyWithin still answers exactly.
TEST(Registration, HintedSearchesFindTheSamePoint) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::uniform_int_distribution<int> g(-50, 50);
  Points3f pts(4000);
  for (std::size_t i = 0; i < pts.size(); ++i)
    pts[i] = i % 2 ? Eigen::Vector3f(u(rng), u(rng), u(rng)) : Eigen::Vector3f(0.002f * Eigen::Vector3f(g(rng), g(rng), g(rng)));
  pts.push_back(pts[10]);  // an exact duplicate
  const PointIndex index(pts);
  std::uniform_int_distribution<std::uint32_t> any(0, std::uint32_t(pts.size() + 10));
  std::uint32_t previous = std::uint32_t(-1);
  int found = 0, missed = 0;  // within the finite radius or not
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3f q = i % 3 ? Eigen::Vector3f(u(rng), u(rng), u(rng))
                                    : Eigen::Vector3f(0.001f * Eigen::Vector3f(g(rng), g(rng), g(rng)));
    std::uint32_t m, mh;
    float d2, d2h;
    for (const float radius : {0.004f, std::numeric_limits<float>::infinity()}) {
      const bool within = std::isinf(radius) ? index.nearest(q, m, d2) : index.nearestWithin(q, radius, m, d2);
      if (!std::isinf(radius)) ++(within ? found : missed);
      for (const std::uint32_t hint : {previous, any(rng), within ? m : 0u}) {
        ASSERT_EQ(index.nearestWithin(q, radius, hint, mh, d2h), within);
        if (within) {
          EXPECT_EQ(mh, m);
          EXPECT_EQ(d2h, d2);
        }
        if (std::isinf(radius)) continue;
        std::uint32_t h = hint;
        EXPECT_EQ(index.anyWithin(q, radius, h), within);
        std::uint32_t mu;
        float d2u;
        ASSERT_EQ(index.nearestWithinUntil(q, radius, 0.002f * 0.002f, hint, mu, d2u), within);
        if (within) {
          EXPECT_TRUE(d2 <= 0.002f * 0.002f ? d2u <= 0.002f * 0.002f : mu == m && d2u == d2);
        }
      }
      if (within) previous = m;
    }
  }
  EXPECT_GT(found, 200);
  EXPECT_GT(missed, 200);
}

// A z-buffer filled at once (dense over its window, or a hash map when the window is too wide for its points)
// answers what inserting each point answers.
TEST(Registration, DepthBufferAssignedAtOnceMatchesInsertedPoints) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f), z(0.5f, 1.5f);
  for (const bool wide : {false, true}) {
    pipeline::DepthBuffer inserted(Eigen::Isometry3f::Identity(), 0.005f);
    pipeline::DepthBuffer assigned = inserted.emptyLike();
    std::vector<pipeline::DepthBuffer::Cell> cells;
    std::vector<float> ranges;
    Points3f pts(2000);
    for (auto& p : pts) p = {u(rng), u(rng), z(rng)};
    if (wide) pts.push_back({500.f, 0.f, 1.f});  // 100,000 cells away: no dense window for 2,001 points
    pts.push_back({0.f, 0.f, -1.f});               // behind the sensor: in neither
    for (const auto& p : pts) {
      inserted.insert(p);
      pipeline::DepthBuffer::Cell c;
      float r;
      if (!assigned.locate(p, c, r)) continue;
      cells.push_back(c);
      ranges.push_back(r);
    }
    EXPECT_EQ(cells.size(), pts.size() - 1);
    assigned.assign(cells, ranges);
    int finite = 0;
    for (int i = 0; i < 4000; ++i) {
      const Eigen::Vector3f q(1.2f * u(rng), 1.2f * u(rng), z(rng));
      std::int64_t key;
      pipeline::DepthBuffer::Cell c;
      float r, rc;
      ASSERT_TRUE(inserted.locate(q, key, r));
      ASSERT_TRUE(assigned.locate(q, c, rc));
      EXPECT_EQ(rc, r);
      EXPECT_EQ(assigned.depth(c), inserted.depth(key));
      EXPECT_EQ(assigned.depth(key), inserted.depth(key));
      finite += std::isfinite(inserted.depth(key));
    }
    EXPECT_GT(finite, 200);  // queries both where points fell and where none did
    EXPECT_LT(finite, 3800);
  }
}

// The shortlist's votes: each cluster keypoint votes for the objects among its nearest model keypoints. The
// rendered object gets the most votes, also with a third of it removed, so it is shortlisted even when the global
// descriptor may pick only one object.
TEST(Registration, LocalFeaturesVoteForTheObjectTheySee) {
  Config config;
  config.recognition.shortlist.vote_objects = 1;  // the most voted object only
  std::vector<ModelViewData> views;
  const std::vector<std::string> shapes{"drill", "hammer", "mug"};
  for (const auto& shape : shapes) {
    auto v = renderViews(shape, 6, config.recognition, config.enrolment, std::int64_t(views.size()) + 1);
    views.insert(views.end(), v.begin(), v.end());
  }
  const auto library = ModelLibrary::build(std::move(views), config.recognition, 1);
  const RecognitionParams& p = config.recognition;
  for (std::size_t s = 0; s < shapes.size(); ++s)
    for (double removed : {0.0, 0.35}) {
      PointCloud q = renderQuery(shapes[s], cameraAt(70.f, 30.f));
      if (removed > 0) {
        // The seed's protocol: the points nearest a surface point removed.
        const Eigen::Vector3f centre = q.points[q.points.size() / 3];
        std::vector<std::pair<float, std::size_t>> d;
        for (std::size_t i = 0; i < q.points.size(); ++i) d.emplace_back((q.points[i] - centre).norm(), i);
        std::sort(d.begin(), d.end());
        PointCloud kept;
        for (std::size_t i = std::size_t(removed * double(d.size())); i < d.size(); ++i) kept.points.push_back(q.points[d[i].second]);
        kept.width = std::uint32_t(kept.points.size());
        q = kept;
      }
      const Described d = describe(q, p);
      const auto votes = pipeline::localFeatureVotes(d.cluster, *library, p.shortlist.vote_neighbours);
      ASSERT_EQ(votes.size(), shapes.size());
      const std::size_t winner = std::size_t(std::max_element(votes.begin(), votes.end()) - votes.begin());
      EXPECT_EQ(library->objects()[winner]->name, shapes[s]) << shapes[s] << " with " << removed << " removed";

      ShortlistParams one = p.shortlist;
      one.max_objects = 1;
      std::set<std::string> objects;
      for (const ModelView* v : pipeline::shortlistViews(d.cluster, *library, one, {})) objects.insert(v->data.object);
      EXPECT_EQ(objects.count(shapes[s]), 1u) << shapes[s] << " with " << removed << " removed";
      EXPECT_LE(objects.size(), 2u) << shapes[s];
    }
}

// A box's quarter turns map most of it onto itself. Turns by multiples of 60 degrees about the principal axes find
// a tea box's quarter turns about its long axis (the ICP slides there from 60 or 120) but not the one about its
// shortest axis; starting at 90 degrees, and about the directions its face normals gather along, finds that too.
TEST(Registration, QuarterTurnsOfABoxAreFoundWithFaceAxesAndSmallerSteps) {
  Config config;
  const RecognitionParams& p = config.recognition;
  const auto library = ModelLibrary::build(renderViews("tea_box", 6, p, config.enrolment, 1), p, 1);
  const ObjectModel& box = *library->findObject("tea_box");
  const auto quarterTurns = [&](float step, bool faces) {
    AlternativeParams alt = p.alternatives;
    alt.turn_step_deg = step;
    alt.normal_axes = faces;
    std::set<int> axes;  // the box's axis each quarter turn is about (0 = its long axis x)
    for (const Eigen::Isometry3f& S : pipeline::nearSymmetries(box, p.icp, alt, p.scoring.inlier_distance)) {
      const Eigen::AngleAxisf turn(S.linear());
      if (std::fabs(turn.angle() * 180.f / float(M_PI) - 90.f) > 10.f) continue;
      int axis = 0;
      turn.axis().cwiseAbs().maxCoeff(&axis);
      axes.insert(axis);
    }
    return axes;
  };
  EXPECT_EQ(quarterTurns(60.f, false), std::set<int>{0}) << "the defaults find the turns about the long axis";
  EXPECT_EQ(quarterTurns(30.f, true), (std::set<int>{0, 2}));
}

// Until confidence: with the early stop at a high score out of the way, RANSAC on a view that aligns stops once
// two right correspondences would have been drawn with the given probability, where the fixed budget runs every
// hypothesis (views that do not align run to the cap); the best alignment is as good.
TEST(Registration, RansacStopsAtConfidenceInsteadOfItsWholeBudget) {
  const Fixture& f = fixture();
  RansacParams fixed = f.config.recognition.ransac;
  fixed.stop_inlier_fraction = 1.f;
  RansacParams confident = fixed;
  confident.confidence = 0.99f;
  const RecognitionParams& p = f.config.recognition;
  const Eigen::Isometry3f T_true = cameraAt(140.f, 35.f);
  const Described d = describe(renderQuery("drill", T_true), p);
  const ObjectModel& drill = *f.library->findObject("drill");
  const auto best = [&](const RansacParams& r, int& iterations) {
    pipeline::Alignment top;
    iterations = 0;
    for (const auto& view : drill.views) {
      const auto a = pipeline::ransacAlign(d.cluster, 0, *view, drill, r, p.scoring.inlier_distance, 1000);
      iterations += a.iterations;
      if (a.valid && (!top.valid || a.score > top.score)) top = a;
    }
    return top;
  };
  int fixed_iterations = 0, confident_iterations = 0;
  const pipeline::Alignment all = best(fixed, fixed_iterations), early = best(confident, confident_iterations);
  EXPECT_EQ(fixed_iterations, fixed.max_iterations * int(drill.views.size()));
  EXPECT_LT(confident_iterations, fixed_iterations);
  ASSERT_TRUE(early.valid);
  EXPECT_LT(early.iterations, confident.max_iterations) << "the view that aligns best stops first";
  EXPECT_GT(early.score, all.score - 0.05f);
  EXPECT_LT(rotationErrorDeg(early.T_object_work.inverse().rotation().cast<double>(), T_true.rotation().cast<double>()), 10.0);
}

}  // namespace
}  // namespace objrec
