// The whole recogniser on rendered objects: identities and poses, occluded identities, scenes with several objects, determinism
// across thread counts, the library swap of live enrolment, and every bad input.
#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "synthetic.hpp"

#include <gtest/gtest.h>

namespace objrec {
namespace {

using testing::cameraAt;
using testing::renderQuery;
using testing::renderViews;

const std::vector<std::string> kShapes{"drill", "mug", "cereal_box", "hammer"};

std::vector<ModelViewData> allViews(const Config& config) {
  std::vector<ModelViewData> views;
  for (const auto& shape : kShapes) {
    auto v = renderViews(shape, 8, config.recognition, config.enrolment, std::int64_t(views.size()) + 1);
    views.insert(views.end(), v.begin(), v.end());
  }
  return views;
}

const std::shared_ptr<const ModelLibrary>& library() {
  static const std::shared_ptr<const ModelLibrary> lib = [] {
    Config c;
    return ModelLibrary::build(allViews(c), c.recognition, 3);
  }();
  return lib;
}


ErrorCode codeOf(const std::function<void()>& fn, std::string* message = nullptr) {
  try {
    fn();
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.code();
  }
  ADD_FAILURE() << "no error";
  return ErrorCode::Internal;
}

TEST(Recognizer, RecognisesRenderedObjectsAtTheirPoses) {
  Config c;
  const Recognizer rec(c.recognition, library());
  int correct = 0, total = 0;
  for (const auto& shape : kShapes)
    for (float az : {30.f, 200.f}) {
      const Eigen::Isometry3f T_true = cameraAt(az, 30.f, 0.75f);
      const RecognitionOutput out = rec.recognize(renderQuery(shape, T_true));
      ASSERT_EQ(out.clusters.size(), 1u) << shape;
      const ClusterResult& r = out.clusters[0];
      EXPECT_EQ(out.catalogue_version, 3u);
      ++total;
      if (r.valid && r.object == shape) ++correct;
      EXPECT_GT(r.timings.total_ms, 0.0);
      EXPECT_GT(r.cluster_size, 100u);
      // The box's symmetries keep its origin (the box centre) in place, so its translation is checked too; a mug
      // turned about its axis moves its origin (the centre of its bounding box, handle included), so for the mug
      // only the fit is checked.
      if (r.object == shape && shape != "mug") {
        EXPECT_LT(translationError(r.T_sensor_object.translation(), T_true.cast<double>().translation()), 0.01) << shape;
      }
      if (r.object == shape) {
        EXPECT_GT(r.fitness, 0.9) << shape;
      }
      if (r.object == shape && (shape == "drill" || shape == "hammer")) {
        EXPECT_LT(rotationErrorDeg(r.T_sensor_object.rotation(), T_true.cast<double>().rotation()), 3.0) << shape;
      }
    }
  EXPECT_GE(correct, total - 1) << correct << " of " << total;
}

TEST(Recognizer, ObjectsThatAreNotEnrolledAreUnknown) {
  Config c;
  const Recognizer rec(c.recognition, library());
  for (const char* shape : {"torus", "ball"}) {
    const auto out = rec.recognize(renderQuery(shape, cameraAt(45.f, 30.f)));
    ASSERT_FALSE(out.clusters.empty());
    const ClusterResult& r = out.clusters[0];
    EXPECT_FALSE(r.valid) << shape << " taken for " << r.object << " at score " << r.score << " (fit "
                          << r.evidence.cluster_explained << ", unobserved " << r.evidence.unobserved << ", residual "
                          << r.evidence.residual_m / std::max(1e-9, r.evidence.noise_m) << " sigma, margin "
                          << r.evidence.margin << ", candidates " << r.candidates.size() << ")";
    EXPECT_EQ(out.clusters[0].object, kUnknownObject);
    EXPECT_NE(out.clusters[0].reason.find("below the acceptance threshold"), std::string::npos) << out.clusters[0].reason;
  }
}

TEST(Recognizer, SceneWithSeveralObjectsGivesOneResultPerObject) {
  Config c;
  const Recognizer rec(c.recognition, library());
  PointCloud scene;
  const Eigen::Isometry3f base = cameraAt(30.f, 35.f, 0.8f);
  const std::vector<std::pair<std::string, Eigen::Vector3f>> placed{{"drill", {-0.18f, 0.f, 0.f}}, {"mug", {0.15f, 0.05f, 0.f}}};
  for (const auto& [shape, offset] : placed) {
    Eigen::Isometry3f T = base;
    T.translation() += base.linear() * offset;
    const PointCloud part = renderQuery(shape, T, "stereo", 3);
    scene.points.insert(scene.points.end(), part.points.begin(), part.points.end());
  }
  scene.width = std::uint32_t(scene.points.size());
  const auto out = rec.recognize(scene);
  std::vector<std::string> found;
  for (const auto& r : out.clusters)
    if (r.valid) found.push_back(r.object);
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, (std::vector<std::string>{"drill", "mug"}));
}

TEST(Recognizer, SameAnswerWhateverTheThreadCount) {
  Config one, two;
  one.recognition.threads = 1;
  two.recognition.threads = 2;
  const Recognizer a(one.recognition, library()), b(two.recognition, library());
  for (const auto& shape : kShapes) {
    const PointCloud q = renderQuery(shape, cameraAt(120.f, 25.f));
    const auto ra = a.recognize(q), rb = b.recognize(q), ra2 = a.recognize(q);
    ASSERT_EQ(ra.clusters.size(), rb.clusters.size());
    for (std::size_t i = 0; i < ra.clusters.size(); ++i) {
      EXPECT_EQ(ra.clusters[i].object, rb.clusters[i].object);
      EXPECT_EQ(ra.clusters[i].view_id, rb.clusters[i].view_id);
      EXPECT_EQ(ra.clusters[i].score, rb.clusters[i].score);
      EXPECT_EQ(ra.clusters[i].fitness, ra2.clusters[i].fitness);
      EXPECT_TRUE(ra.clusters[i].T_sensor_object.isApprox(rb.clusters[i].T_sensor_object, 0.0)) << shape;
    }
  }
}

TEST(Recognizer, AMugWithItsHandleHiddenIsTurnedToTheMiddleOfTheTurnsThatFit) {
  // Seen from the side away from its handle (+x), a mug fits every turn that keeps the handle behind its body;
  // the answer is the middle of them, so it is never more than half that arc off.
  Config c;
  const Recognizer rec(c.recognition, library());
  RecognitionParams no_sweep = c.recognition;
  no_sweep.alternatives.sweep_step_deg = 0;
  const Recognizer plain(no_sweep, library());
  double worst = 0, worst_plain = 0;
  for (float az : {165.f, 180.f, 195.f})
    for (float el : {10.f, 20.f}) {  // from level it also looks the same upside down
      const Eigen::Isometry3f T_true = cameraAt(az, el);
      const PointCloud q = renderQuery("mug", T_true);
      const auto error_deg = [&](const ClusterResult& r) {
        return rotationErrorDeg(r.T_sensor_object.rotation(), T_true.cast<double>().rotation());
      };
      const ClusterResult r = rec.recognize(q).clusters.at(0);
      const ClusterResult r_plain = plain.recognize(q).clusters.at(0);
      ASSERT_EQ(r.object, "mug") << az << " " << el;
      EXPECT_TRUE(r.valid) << r.reason;
      worst = std::max(worst, error_deg(r));
      if (r_plain.object == "mug") worst_plain = std::max(worst_plain, error_deg(r_plain));
    }
  EXPECT_LT(worst, 20.0) << "measured: 15 deg at worst, 85 deg without the sweep";
  EXPECT_GT(worst_plain, worst);
}

TEST(Recognizer, ASwappedLibraryIsUsedByTheNextRequest) {
  Config c;
  Recognizer rec(c.recognition, library());
  const PointCloud q = renderQuery("hammer", cameraAt(70.f, 30.f));
  ASSERT_EQ(rec.recognize(q).clusters.at(0).object, "hammer");
  std::vector<ModelViewData> without_hammer;
  for (const auto& v : library()->views())
    if (v->data.object != "hammer") without_hammer.push_back(v->data);
  const auto smaller = ModelLibrary::build(without_hammer, c.recognition, 4, library());
  EXPECT_EQ(smaller->objects().size(), kShapes.size() - 1);
  // Unchanged objects are shared with the previous library, not rebuilt.
  EXPECT_EQ(smaller->findObject("mug"), library()->findObject("mug"));
  // ... unless what their near-symmetries were computed from has changed.
  RecognitionParams fewer_twins = c.recognition;
  fewer_twins.alternatives.max_per_object = 1;
  const auto rebuilt = ModelLibrary::build(without_hammer, fewer_twins, 5, library());
  EXPECT_NE(rebuilt->findObject("mug"), library()->findObject("mug"));
  EXPECT_LE(rebuilt->findObject("mug")->near_symmetries.size(), 1u);
  RecognitionParams stricter = c.recognition;
  stricter.alternatives.revolution_min_overlap = 0.95f;  // the mug's body keeps 0.85-0.9 of it
  const auto strict = ModelLibrary::build(without_hammer, stricter, 5, library());
  ASSERT_TRUE(library()->findObject("mug")->near_revolution);
  EXPECT_FALSE(strict->findObject("mug")->near_revolution);
  rec.setLibrary(smaller);
  const auto out = rec.recognize(q);
  EXPECT_EQ(out.catalogue_version, 4u);
  EXPECT_NE(out.clusters.at(0).object, "hammer");
}

TEST(Recognizer, RequestOptionsRestrictAndCrop) {
  Config c;
  const Recognizer rec(c.recognition, library());
  const Eigen::Isometry3f T = cameraAt(10.f, 30.f);
  const PointCloud q = renderQuery("drill", T);
  RequestOptions only_mug;
  only_mug.candidate_objects = {"mug"};
  const auto r = rec.recognize(q, only_mug);
  ASSERT_FALSE(r.clusters.empty());
  EXPECT_NE(r.clusters[0].object, "drill");
  // A crop box away from the object leaves nothing to recognise: an answer with no clusters, not an error.
  RequestOptions crop;
  crop.crop_box = Aabb{Eigen::Vector3f(5, 5, 5), Eigen::Vector3f(6, 6, 6)};
  EXPECT_TRUE(rec.recognize(q, crop).clusters.empty());
}

TEST(Recognizer, BadInputGetsANamedError) {
  Config c;
  c.recognition.input.max_points = 100000;
  const Recognizer rec(c.recognition, library());
  std::string msg;
  EXPECT_EQ(codeOf([&] { rec.recognize(PointCloud{}); }, &msg), ErrorCode::InvalidInput);
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;

  PointCloud nans;
  nans.points.assign(5000, Eigen::Vector3f::Constant(std::nanf("")));
  EXPECT_EQ(codeOf([&] { rec.recognize(nans); }, &msg), ErrorCode::InvalidInput);
  EXPECT_NE(msg.find("no finite points"), std::string::npos) << msg;

  PointCloud tiny;
  tiny.points.assign(10, Eigen::Vector3f(0.f, 0.f, 1.f));
  EXPECT_EQ(codeOf([&] { rec.recognize(tiny); }, &msg), ErrorCode::InvalidInput);
  EXPECT_NE(msg.find("only 10 finite points"), std::string::npos) << msg;

  PointCloud huge;
  huge.points.assign(100001, Eigen::Vector3f(0.f, 0.f, 1.f));
  EXPECT_EQ(codeOf([&] { rec.recognize(huge); }, &msg), ErrorCode::InvalidInput);
  EXPECT_NE(msg.find("more than the limit"), std::string::npos) << msg;

  const PointCloud q = renderQuery("mug", cameraAt(0.f, 30.f));
  RequestOptions unknown;
  unknown.candidate_objects = {"teapot"};
  EXPECT_EQ(codeOf([&] { rec.recognize(q, unknown); }, &msg), ErrorCode::NotFound);
  EXPECT_NE(msg.find("teapot"), std::string::npos);
  EXPECT_NE(msg.find("mug"), std::string::npos) << "the message lists what is enrolled: " << msg;

  RequestOptions late;
  late.deadline = std::chrono::steady_clock::now() - std::chrono::milliseconds(1);
  EXPECT_EQ(codeOf([&] { rec.recognize(q, late); }, &msg), ErrorCode::Timeout);

  RequestOptions bad_box;
  bad_box.crop_box = Aabb{Eigen::Vector3f(1, 1, 1), Eigen::Vector3f(0, 0, 0)};
  EXPECT_EQ(codeOf([&] { rec.recognize(q, bad_box); }), ErrorCode::InvalidInput);
}

// The seed's occlusion protocol: every point within a radius of `centre` removed, the radius taking `share`.
PointCloud occludeAround(const PointCloud& cloud, const Eigen::Vector3f& centre, double share) {
  std::vector<float> d;
  for (const auto& p : cloud.points) d.push_back((p - centre).norm());
  std::vector<float> sorted = d;
  const std::size_t k = std::size_t(share * double(sorted.size()));
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(k), sorted.end());
  PointCloud out;
  for (std::size_t i = 0; i < d.size(); ++i)
    if (d[i] >= sorted[k]) out.points.push_back(cloud.points[i]);
  out.width = std::uint32_t(out.points.size());
  return out;
}

// Occlusion hides part of an object's surface. A drill with its handle hidden is still a drill, though a bottle's
// surface is covered better by its body: objects compete by the identity score, in which model surface that the
// sensor has no return for counts less than surface it saw past.
TEST(Recognizer, OccludedObjectsKeepTheirIdentity) {
  Config c;
  std::vector<ModelViewData> views;
  for (const char* shape : {"drill", "bottle", "hammer", "wrench"}) {
    auto v = renderViews(shape, 8, c.recognition, c.enrolment, std::int64_t(views.size()) + 1);
    views.insert(views.end(), v.begin(), v.end());
  }
  const auto lib = ModelLibrary::build(std::move(views), c.recognition, 2);
  RecognitionParams by_decision_score = c.recognition;
  by_decision_score.scoring.unobserved_weight = 1;  // the identity score is then the decision score
  const Recognizer rec(c.recognition, lib), rec_decision(by_decision_score, lib);
  int right = 0, right_decision = 0, n = 0;
  for (float az = 0; az < 360; az += 45) {
    const PointCloud full = renderQuery("drill", cameraAt(az, 30.f), "stereo", 20 + n);
    for (int quarter = 0; quarter < 4; ++quarter, ++n) {
      const PointCloud q = occludeAround(full, full.points[full.points.size() * std::size_t(quarter) / 4], 0.35);
      const auto out = rec.recognize(q);
      const auto out_decision = rec_decision.recognize(q);
      ASSERT_FALSE(out.clusters.empty());
      ASSERT_FALSE(out_decision.clusters.empty());
      const ClusterResult& r = out.clusters[0];
      right += r.best_candidate == "drill";
      right_decision += out_decision.clusters[0].best_candidate == "drill";
      // Candidates come in the order of the identity score; the winner is accepted by its decision score.
      for (std::size_t k = 1; k < r.candidates.size(); ++k)
        EXPECT_GE(r.candidates[k - 1].identity_score, r.candidates[k].identity_score);
      EXPECT_EQ(r.score, r.candidates.at(0).score);
      EXPECT_EQ(r.valid, r.score >= c.recognition.scoring.accept_threshold);
    }
  }
  EXPECT_GE(right, n * 5 / 6) << "of " << n << " drills with 35 % hidden";
  EXPECT_GT(right, right_decision + 2) << "choosing objects by the decision score confuses more drills with bottles";
}

TEST(Recognizer, AnObjectSplitByAnOccluderInFrontIsRecognisedWhole) {
  Config c;
  RecognitionParams apart = c.recognition;
  apart.grouping.join_fragments = false;
  const Recognizer joined(c.recognition, library()), separate(apart, library());
  const std::string shape = "hammer";
  const float band = 0.03f;  // half-width of the hidden band, as a tangent of the viewing angle (about 2.4 cm)
  int whole = 0, whole_apart = 0, n = 0;
  for (float az : {20.f, 65.f, 110.f, 155.f, 200.f, 245.f, 290.f, 335.f}) {
    const Eigen::Isometry3f T_true = cameraAt(az, 30.f, 0.8f);
    const PointCloud full = renderQuery(shape, T_true, "stereo", 40 + n++);
    // A post 12 cm in front of the hammer hides a vertical band through its middle: the hammer falls apart into
    // clusters (head, handle), with the post's points between them and the sensor.
    float mid = 0;
    for (const auto& p : full.points) mid += p.x() / p.z();
    mid /= float(full.points.size());
    PointCloud q = full;
    q.points.clear();
    for (const auto& p : full.points) {
      if (std::abs(p.x() / p.z() - mid) > band) q.points.push_back(p);
      else if (std::abs(p.x() / p.z() - mid) < band - 0.015f) q.points.push_back(p * ((p.norm() - 0.12f) / p.norm()));
    }
    q.width = std::uint32_t(q.points.size());
    const auto count = [&](const RecognitionOutput& out) {
      int found = 0;
      for (const auto& r : out.clusters)
        found += r.valid && r.object == shape && (r.T_sensor_object.translation() - T_true.translation().cast<double>()).norm() < 0.02;
      return found;
    };
    const RecognitionOutput out = joined.recognize(q), out_apart = separate.recognize(q);
    whole += count(out) == 1;
    whole_apart += count(out_apart) == 1;
  }
  EXPECT_GE(whole, n - 1) << "hammers split by a post recognised once, at their place, of " << n;
  EXPECT_GT(whole, whole_apart) << "without joining the fragments";
}

TEST(Recognizer, AnEmptyLibraryAnswersWithAReason) {
  Config c;
  const Recognizer rec(c.recognition, ModelLibrary::build({}, c.recognition, 0));
  const auto out = rec.recognize(renderQuery("mug", cameraAt(0.f, 30.f)));
  ASSERT_EQ(out.clusters.size(), 1u);
  EXPECT_FALSE(out.clusters[0].valid);
  EXPECT_NE(out.clusters[0].reason.find("no views"), std::string::npos);
}


// Occluded drills and hammers (35 % of the points removed around one of them, the seed's protocol): how many are
// accepted as the right object within 5 degrees of their pose.
int rightAtPose(const Recognizer& rec, int& total) {
  int right = 0;
  total = 0;
  for (const char* shape : {"drill", "hammer"})
    for (float az = 10; az < 360; az += 45)
      for (int centre = 0; centre < 2; ++centre, ++total) {
        const Eigen::Isometry3f T_true = cameraAt(az, 35.f, 0.75f);
        const PointCloud full = renderQuery(shape, T_true, "stereo", 40 + std::uint64_t(total));
        const PointCloud q = occludeAround(full, full.points[full.points.size() * std::size_t(1 + 2 * centre) / 4], 0.35);
        const RecognitionOutput out = rec.recognize(q);
        if (out.clusters.empty()) continue;
        const ClusterResult& r = out.clusters[0];
        const double rre = rotationErrorDeg(r.T_sensor_object.rotation(), T_true.cast<double>().rotation());
        right += r.valid && r.object == shape && rre < 5.0 ? 1 : 0;
      }
  return right;
}

// A rejected cluster is aligned once more against more views of each shortlisted object, with other random
// streams, and the second answer counts only when it is accepted. With one view per object the first try often
// aligns an occluded drill or hammer badly (25 of 32 right when this was written, 29 with the second try).
TEST(Recognizer, ARejectedOccludedObjectIsAlignedAgainOnMoreViews) {
  Config c;
  RecognitionParams once = c.recognition;
  once.shortlist.views_per_object = 1;
  RecognitionParams again = once;
  again.shortlist.retry_views_per_object = 8;
  int n = 0;
  const int right_once = rightAtPose(Recognizer(once, library()), n);
  const int right_again = rightAtPose(Recognizer(again, library()), n);
  EXPECT_GE(right_again, right_once + 3) << "of " << n;
  EXPECT_GE(right_again, n - 4) << "of " << n;
}

}  // namespace
}  // namespace objrec
