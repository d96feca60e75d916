// A database split into shards by object (issue 15 section 3), with real processes on loopback: objrec-enroll
// split makes the same split every time, balanced by views; one objrec-service per shard (--shard K/N) and an
// objrec::Client that sends each request to every shard and merges the answers give the identities and poses of
// the whole database (the same library call offline); killing a shard's only instance gives answers that name
// the shard as missing, within the timeout, and never as complete. The merge's rules are checked first on
// hand-made answers, without DDS.
#include "support/service_fixture.hpp"

#include "objrec/acceptance.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/shard_merge.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <set>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 228;  // 228..232: above every other executable's base (5 domains for the 8 tests)
const Watchdog watchdog(std::chrono::seconds(600));

using Clock = std::chrono::steady_clock;
namespace fleet = dds::fleet;

// ---- the merge's rules, on hand-made answers ----------------------------------------------------------------

CandidateScore candidate(const std::string& object, double identity, double acceptance, double margin) {
  CandidateScore c;
  c.object = object;
  c.identity_score = identity;
  c.score = acceptance;
  c.evidence.acceptance = acceptance;
  c.evidence.margin = margin;
  return c;
}

ClusterResult detection(std::vector<CandidateScore> candidates, const Eigen::Vector3f& centre, std::size_t size) {
  ClusterResult d;
  d.candidates = std::move(candidates);
  d.best_candidate = d.candidates.front().object;
  d.identity_score = d.candidates.front().identity_score;
  d.score = d.candidates.front().score;
  d.evidence = d.candidates.front().evidence;
  d.cluster_size = size;
  d.cluster_centroid = centre;
  d.cluster_box.min = centre - Eigen::Vector3f::Constant(0.05f);
  d.cluster_box.max = centre + Eigen::Vector3f::Constant(0.05f);
  d.T_sensor_object.translation() = centre.cast<double>();
  return d;
}

double sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }
double logit(double p) { return std::log(p / (1.0 - p)); }

TEST(ShardRules, TheBestIdentityWinsAndTheMarginIsTakenOverEveryShard) {
  ShardMergeParams params;  // the defaults: decide_by calibrated, threshold 0.707
  const double w = params.acceptance.weights[5];
  ASSERT_GT(w, 0) << "the margin's weight; this test needs a margin that matters";
  // One cluster seen by two shards. Shard 1 knows mug (identity 0.80) and cup (0.70): margin 0.10. Shard 2 knows
  // bowl alone (0.78, lone: its acceptance was computed with lone_margin).
  const Eigen::Vector3f at(0.1f, 0.0f, 0.8f);
  ShardOutput s1{"1/2", {}}, s2{"2/2", {}};
  s1.output.clusters.push_back(detection({candidate("mug", 0.80, 0.75, 0.10), candidate("cup", 0.70, 0.40, -0.10)}, at, 500));
  s2.output.clusters.push_back(detection({candidate("bowl", 0.78, 0.85, 0.0)}, at + Eigen::Vector3f(0.01f, 0, 0), 500));
  s1.output.catalogue_version = 3;
  s2.output.catalogue_version = 4;
  // The answers' order does not matter.
  for (const bool reversed : {false, true}) {
    const RecognitionOutput out = reversed ? mergeShardOutputs({s2, s1}, params) : mergeShardOutputs({s1, s2}, params);
    ASSERT_EQ(out.clusters.size(), 1u) << "the two shards' detections are one cluster";
    const ClusterResult& c = out.clusters.front();
    EXPECT_EQ(c.best_candidate, "mug");
    ASSERT_EQ(c.candidates.size(), 3u);
    EXPECT_EQ(c.candidates[0].object, "mug");
    EXPECT_EQ(c.candidates[1].object, "bowl");
    EXPECT_EQ(c.candidates[2].object, "cup");
    // The lead over the next object of the whole database: bowl's 0.78, not cup's 0.70.
    EXPECT_NEAR(c.evidence.margin, 0.02, 1e-12);
    EXPECT_NEAR(c.candidates[1].evidence.margin, -0.02, 1e-12);
    // Only the margin's term of the acceptance model moves.
    const double mug = sigmoid(logit(0.75) + w * (0.02 - 0.10));
    EXPECT_NEAR(c.candidates[0].evidence.acceptance, mug, 1e-9);
    EXPECT_NEAR(c.score, mug, 1e-9);
    const double bowl = sigmoid(logit(0.85) + w * (-0.02 - params.acceptance.lone_margin));
    EXPECT_NEAR(c.candidates[1].evidence.acceptance, bowl, 1e-9);
    // The decision is the threshold's on the merged score: shard 1's 0.75 would pass, the merged score does not.
    ASSERT_LT(mug, params.scoring.accept_threshold);
    EXPECT_FALSE(c.valid);
    EXPECT_EQ(c.object, kUnknownObject);
    EXPECT_NE(c.reason.find("below the acceptance threshold"), std::string::npos) << c.reason;
    EXPECT_EQ(out.catalogue_version, 7u);
    // A request's own threshold decides instead.
    const RecognitionOutput lenient = mergeShardOutputs({s1, s2}, params, 0.1f);
    EXPECT_TRUE(lenient.clusters.front().valid);
    EXPECT_EQ(lenient.clusters.front().object, "mug");
  }
}

TEST(ShardRules, ClustersApartStayApartAndALoneShardKeepsItsDecision) {
  ShardMergeParams params;
  ShardOutput s1{"1/2", {}}, s2{"2/2", {}};
  s1.output.clusters.push_back(detection({candidate("mug", 0.9, 0.95, 0.0)}, Eigen::Vector3f(0, 0, 1), 800));
  s2.output.clusters.push_back(detection({candidate("drill", 0.9, 0.95, 0.0)}, Eigen::Vector3f(0.5f, 0, 1), 300));
  const RecognitionOutput out = mergeShardOutputs({s1, s2}, params);
  ASSERT_EQ(out.clusters.size(), 2u);
  EXPECT_EQ(out.clusters[0].best_candidate, "mug") << "largest cluster first";
  EXPECT_EQ(out.clusters[1].best_candidate, "drill");
  // Each is alone in its cluster: lone_margin before and after, the acceptance unchanged.
  EXPECT_NEAR(out.clusters[0].score, 0.95, 1e-9);
  EXPECT_TRUE(out.clusters[0].valid);
  // One shard with a cluster, the other saw nothing: that shard's answer as it was.
  const RecognitionOutput one = mergeShardOutputs({s1, ShardOutput{"2/2", {}}}, params);
  ASSERT_EQ(one.clusters.size(), 1u);
  EXPECT_NEAR(one.clusters[0].score, 0.95, 1e-9);
  EXPECT_THROW(mergeShardOutputs({}, params), Error);
}

TEST(ShardRules, ShardNamesAreParsedOrRefusedWithTheReason) {
  EXPECT_EQ(fleet::parseShard("2/4").index, 2u);
  EXPECT_EQ(fleet::parseShard("2/4").count, 4u);
  EXPECT_FALSE(fleet::parseShard("").sharded());
  for (const char* bad : {"0/4", "5/4", "4", "/4", "2/", "a/b", "-1/4", "1/99999"}) {
    try {
      fleet::parseShard(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(fleet::shardPartition(fleet::parseShard("1/3"), "a*b"), "objrec.shard.1.of.3.a_b");
  EXPECT_NE(fleet::shardPartition(fleet::parseShard("1/3"), "a"), fleet::instancePartition("a"));
}

// ---- real processes -------------------------------------------------------------------------------------------

class Shards : public ::testing::Test {
 protected:
  void SetUp() override {
    // Five objects, so that two and three shards each hold more than one object somewhere.
    dataset = makeDatabase(smallSpec({"cereal_box", "mug", "hammer", "bottle", "drill"}, 10), tmp);
    domain = kDomainBase + testIndex() % 5;  // the 5 Shards tests follow the 3 ShardRules ones: 228..232, distinct
    for (const Query& query : readQueries(dataset)) queries.push_back(query);
    std::ofstream(tmp / "fleet.yaml") << "dds:\n  fleet:\n    member_timeout_ms: 2000\n";
  }
  /// objrec-enroll split of models.db into `n` shards under `out`; returns its JSON report.
  nlohmann::json split(int n, const std::string& out) {
    const ProcessResult r = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(tmp / "models.db") + " --json split --shards " +
                                           std::to_string(n) + " --out " + q(out), tmp.path());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }
  std::unique_ptr<ServiceProcess> start(const std::string& id, const std::string& db, const std::string& shard) {
    std::vector<std::string> args = {"--service-id", id, "--config", tmp / "fleet.yaml", "--no-ros", "--shard", shard};
    return std::make_unique<ServiceProcess>(ServiceOptions{db, domain, 1, 64, args, tmp / (id + ".log")});
  }
  static bool waitForShards(Client& c, std::size_t n, std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      std::size_t ready = 0;
      for (const auto& i : c.instances()) ready += (i.addressable && !i.shard.empty()) ? 1 : 0;
      if (ready >= n) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }
  ClientOptions client() const {
    ClientOptions c = clientOptions(domain);
    c.fleet.member_timeout = std::chrono::milliseconds(2000);
    return c;  // shard_merge: the defaults, as the services' (no recognition section in fleet.yaml)
  }

  /// Every query against the whole database offline and against `n` shard services: the same identities and
  /// poses, every part answered once.
  void expectSameAsWhole(int n) {
    const std::string dir = tmp / ("split" + std::to_string(n));
    const nlohmann::json report = split(n, dir);
    ASSERT_EQ(report.size(), std::size_t(n));
    std::vector<std::unique_ptr<ServiceProcess>> services;
    for (int k = 1; k <= n; ++k)
      services.push_back(start("shard" + std::to_string(k), report[std::size_t(k - 1)]["file"].get<std::string>(),
                              std::to_string(k) + "/" + std::to_string(n)));
    Client c(client());
    ASSERT_TRUE(waitForShards(c, std::size_t(n), 60s)) << services.front()->log();
    const Config config;
    const Recognizer whole(config.recognition, loadModelLibrary(tmp / "models.db", config.recognition));
    std::set<std::string> ids;
    int valid = 0, score_differs = 0;
    for (const Query& query : queries) {
      const PointCloud cloud = loadCloud(query.file);
      const RecognitionOutput expected = whole.recognize(cloud, RequestOptions{});
      const RecognitionReply r = c.recognize(cloud, RequestOptions{}, 60s);
      ASSERT_TRUE(r.ok()) << query.id << ": " << toString(r.status) << " " << r.message;
      EXPECT_TRUE(r.missing_shards.empty()) << query.id;
      ASSERT_EQ(r.shards.size(), std::size_t(n)) << query.id;
      EXPECT_TRUE(ids.insert(r.request_id).second) << "request id " << r.request_id << " answered twice";
      ASSERT_EQ(r.output.clusters.size(), expected.clusters.size()) << query.id;
      for (std::size_t i = 0; i < expected.clusters.size(); ++i) {
        const ClusterResult& e = expected.clusters[i];
        const ClusterResult& g = r.output.clusters[i];
        EXPECT_EQ(g.valid, e.valid) << query.id << " cluster " << i << ": " << g.reason << " / " << e.reason;
        EXPECT_EQ(g.object, e.object) << query.id << " cluster " << i;
        EXPECT_EQ(g.best_candidate, e.best_candidate) << query.id << " cluster " << i;
        EXPECT_LT((g.T_sensor_object.translation() - e.T_sensor_object.translation()).norm(), 1e-6) << query.id;
        EXPECT_LT((g.T_sensor_object.linear() - e.T_sensor_object.linear()).norm(), 1e-6) << query.id;
        EXPECT_NEAR(g.fitness, e.fitness, 1e-9) << query.id;
        valid += e.valid ? 1 : 0;
        if (std::abs(g.score - e.score) > 1e-6) ++score_differs;
      }
    }
    std::printf("%d shards: %zu queries, %d recognised, decision scores that differ from the whole database's: %d\n", n,
                queries.size(), valid, score_differs);
    EXPECT_GT(valid, 0) << "nothing recognised: the comparison would show nothing";
    // Every part of every request answered once, each by the instance of its shard.
    std::size_t parts = 0;
    for (auto& s : services) {
      EXPECT_EQ(s->stop(), 0) << s->log();
      for (const auto& [id, calls] : replies(s->log())) {
        EXPECT_EQ(calls, 1) << id;
        ++parts;
      }
    }
    EXPECT_EQ(parts, queries.size() * std::size_t(n));
  }

  TempDir tmp{"shards"};
  std::string dataset;
  int domain = 0;
  std::vector<Query> queries;
};

// The same database split twice gives the same shards; views are balanced (no shard more than one object's views
// above another); every object is in exactly one shard.
TEST_F(Shards, SplitIsDeterministicAndBalancedByViews) {
  const nlohmann::json a = split(3, tmp / "a"), b = split(3, tmp / "b");
  ASSERT_EQ(a.size(), 3u);
  std::set<std::string> seen;
  std::size_t most = 0, least = SIZE_MAX;
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(a[k]["object_names"], b[k]["object_names"]) << "shard " << k + 1;
    EXPECT_EQ(a[k]["shard"], std::to_string(k + 1) + "/3");
    for (const auto& name : a[k]["object_names"]) EXPECT_TRUE(seen.insert(name.get<std::string>()).second) << name;
    most = std::max(most, a[k]["views"].get<std::size_t>());
    least = std::min(least, a[k]["views"].get<std::size_t>());
    // The file holds what the report says.
    auto db = ModelDatabase::open(a[k]["file"].get<std::string>(), OpenMode::ReadOnly);
    std::set<std::string> in_file;
    for (const auto& o : db.listObjects()) in_file.insert(o.name);
    EXPECT_EQ(in_file.size(), a[k]["objects"].get<std::size_t>());
  }
  EXPECT_EQ(seen.size(), 5u);
  EXPECT_LE(most - least, 4u) << "views per object: 4";
  // A split into more shards than objects, an existing file, a missing --out: refused, naming the problem.
  const ProcessResult many = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(tmp / "models.db") + " split --shards 9 --out " +
                                            q(tmp / "c"), tmp.path());
  EXPECT_NE(many.exit_code, 0);
  EXPECT_NE(many.err.find("9 shards need at least as many objects"), std::string::npos) << many.err;
  const ProcessResult again = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(tmp / "models.db") + " split --shards 3 --out " +
                                             q(tmp / "a"), tmp.path());
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.err.find("exists"), std::string::npos) << again.err;
}

TEST_F(Shards, TwoShardsAnswerAsTheWholeDatabase) { expectSameAsWhole(2); }

TEST_F(Shards, ThreeShardsAnswerAsTheWholeDatabase) { expectSameAsWhole(3); }

// The only instance of shard 2/2 killed: each answer names shard 2/2 as missing, comes within the timeout (plus
// the client's grace), holds shard 1/2's part, and is never OK.
TEST_F(Shards, KillingAShardsOnlyInstanceNamesTheMissingShard) {
  const nlohmann::json report = split(2, tmp / "split");
  auto s1 = start("shard1", report[0]["file"].get<std::string>(), "1/2");
  auto s2 = start("shard2", report[1]["file"].get<std::string>(), "2/2");
  Client c(client());
  ASSERT_TRUE(waitForShards(c, 2, 60s)) << s1->log() << s2->log();
  const PointCloud cloud = loadCloud(queries.front().file);
  const RecognitionReply before = c.recognize(cloud, RequestOptions{}, 60s);
  ASSERT_TRUE(before.ok()) << before.message;
  EXPECT_TRUE(before.missing_shards.empty());
  ASSERT_EQ(s2->stop(SIGKILL), 128 + SIGKILL);
  const auto timeout = 4000ms;
  std::set<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = Clock::now();
    const RecognitionReply r = c.recognize(cloud, RequestOptions{}, timeout);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    EXPECT_EQ(r.status, ReplyStatus::Partial) << i << ": " << toString(r.status) << " " << r.message;
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.missing_shards, std::vector<std::string>{"2/2"}) << r.message;
    EXPECT_NE(r.message.find("shard 2/2"), std::string::npos) << r.message;
    EXPECT_LE(ms, double(timeout.count()) + 500.0) << "answered after the timeout";
    ASSERT_EQ(r.shards.size(), 2u);
    EXPECT_TRUE(r.shards[0].status == ReplyStatus::Ok || r.shards[0].status == ReplyStatus::NoMatch) << r.shards[0].message;
    EXPECT_TRUE(ids.insert(r.request_id).second) << "answered twice";
    std::printf("shard 2/2 killed, request %d: %s in %.0f ms: %s\n", i, toString(r.status), ms, r.message.c_str());
  }
  expectCleanStop(s1);
  for (const auto& [id, calls] : replies(s1->log())) EXPECT_EQ(calls, 1) << id;
}

// A sharded instance does not serve the unaddressed path: a client that does not address instances (as before
// the fleet) finds no service rather than an answer from half of the database.
TEST_F(Shards, AShardDoesNotAnswerUnaddressedRequests) {
  const nlohmann::json report = split(2, tmp / "split");
  auto s1 = start("shard1", report[0]["file"].get<std::string>(), "1/2");
  std::this_thread::sleep_for(2500ms);  // past its join wait
  ClientOptions o = client();
  o.fleet.address_instances = false;
  o.discovery_timeout = 1500ms;
  Client c(o);
  const RecognitionReply r = c.recognize(loadCloud(queries.front().file), RequestOptions{}, 1500ms);
  EXPECT_EQ(r.status, ReplyStatus::NoService) << toString(r.status) << " " << r.message;
  EXPECT_NE(s1->log().find("shard=1/2"), std::string::npos) << s1->log();
  EXPECT_EQ(s1->log().find("serving=yes"), std::string::npos) << s1->log();
  expectCleanStop(s1);
}

}  // namespace
}  // namespace objrec::itest
