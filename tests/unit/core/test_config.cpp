// The config table: defaults print as valid YAML, every key round-trips, and bad keys or values name themselves.
#include "objrec/config.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

namespace objrec {
namespace {

std::string configError(const std::string& yaml) {
  try {
    parseConfig(yaml, "test.yaml");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Config);
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << yaml;
  return "";
}

TEST(Config, PrintedDefaultsParseBackToTheSameValues) {
  Config defaults;
  const std::string yaml = configToYaml(defaults, true);
  EXPECT_NE(yaml.find("# "), std::string::npos);
  EXPECT_NE(yaml.find("fpfh_radii"), std::string::npos);
  EXPECT_EQ(configToYaml(parseConfig(yaml), false), configToYaml(defaults, false));
}

TEST(Config, EveryChangedValueRoundTrips) {
  Config c;
  c.recognition.threads = 2;
  c.recognition.features.fpfh_radii = {0.01f, 0.02f, 0.04f};
  c.recognition.scoring.decide_by = ScoreKind::Fitness;
  c.recognition.scoring.accept_threshold = 0.66f;
  c.recognition.preprocess.crop_enabled = true;
  c.recognition.preprocess.crop_min = {-0.5f, -0.4f, 0.2f};
  c.recognition.preprocess.min_point_confidence = 0.25f;
  c.recognition.preprocess.use_world_transform = true;
  c.recognition.preprocess.T_world_sensor.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  c.recognition.ransac.seed = 7;
  c.enrolment.register_to_object = true;
  const Config back = parseConfig(configToYaml(c, false));
  EXPECT_EQ(configToYaml(back, false), configToYaml(c, false));
  EXPECT_EQ(back.recognition.features.fpfh_radii.size(), 3u);
  EXPECT_EQ(back.recognition.scoring.decide_by, ScoreKind::Fitness);
  EXPECT_NEAR(back.recognition.preprocess.T_world_sensor.translation().y(), 0.2, 1e-6);
  EXPECT_FLOAT_EQ(back.recognition.preprocess.min_point_confidence, 0.25f);
}

TEST(Config, PartialFilesKeepDefaults) {
  const Config c = parseConfig("recognition:\n  scoring: {accept_threshold: 0.7}\n");
  EXPECT_FLOAT_EQ(c.recognition.scoring.accept_threshold, 0.7f);
  EXPECT_EQ(c.recognition.features.fpfh_radii, Config().recognition.features.fpfh_radii);
  EXPECT_NO_THROW(parseConfig(""));
}

TEST(Config, TheStereoSectionBelongsToObjrecStereo) {
  // One file holds every parameter: the core leaves `stereo:` to objrec_stereo, and only that top-level key.
  const Config c = parseConfig("recognition:\n  scoring: {accept_threshold: 0.7}\nstereo:\n  matcher: {algorithm: sgbm}\n");
  EXPECT_FLOAT_EQ(c.recognition.scoring.accept_threshold, 0.7f);
  EXPECT_NE(configError("stereoo:\n  matcher: {algorithm: sgbm}\n").find("stereoo"), std::string::npos);
  EXPECT_NE(configError("recognition:\n  stereo: {}\n").find("recognition.stereo"), std::string::npos);
}

TEST(Config, BadKeysAndValuesAreNamed) {
  EXPECT_NE(configError("recognition:\n  scoring: {acept_threshold: 0.7}\n").find("recognition.scoring.acept_threshold"),
            std::string::npos);
  EXPECT_NE(configError("recognition:\n  scoring: {accept_threshold: 1.7}\n").find("outside its valid range"), std::string::npos);
  EXPECT_NE(configError("recognition:\n  preprocess: {min_point_confidence: 1.5}\n").find("recognition.preprocess.min_point_confidence"),
            std::string::npos);
  EXPECT_NE(configError("recognition:\n  threads: many\n").find("recognition.threads"), std::string::npos);
  EXPECT_NE(configError("recognition:\n  threads: 1.5\n").find("integer"), std::string::npos);
  EXPECT_NE(configError("recognition:\n  scoring: {decide_by: votes}\n").find("fitness, coverage, combined or calibrated"), std::string::npos);
  EXPECT_NE(configError("recognition:\n  features: {fpfh_radii: 0.02}\n").find("list"), std::string::npos);
  EXPECT_NE(configError("recognition: [1, 2]\n").find("mapping"), std::string::npos);
  EXPECT_NE(configError("recognition:\n  features: {voxel_size: 0.01, normal_radius: 0.01}\n").find("normal_radius"),
            std::string::npos);
  EXPECT_NE(configError("{{{").find("not valid YAML"), std::string::npos);
  // A list used as a key escaped as yaml-cpp's exception (found by scripts/fuzz.sh).
  EXPECT_NE(configError("recognition:\n  preprocess:\n    ? [a, b]\n    : 1\n").find("line 3: a key must be a plain name"),
            std::string::npos);
}

TEST(Config, MissingFileIsNotFound) {
  try {
    loadConfig("/nonexistent/objrec.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NotFound);
  }
}

}  // namespace
}  // namespace objrec
