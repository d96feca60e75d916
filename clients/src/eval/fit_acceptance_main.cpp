// objrec-fit-acceptance: fits the acceptance model (objrec/acceptance.hpp) to objrec-eval --evidence files and
// writes its coefficients and threshold into a config file.
//
//   objrec-fit-acceptance --evidence A.csv [--evidence B.csv ...] [--validate C.csv ...]
//                         [--unknown-rejection 0.97] [--l2 0.01] [--features a,b,...] [--config IN.yaml]
//                         [--write OUT.yaml]
//
// A row is positive when its cluster's best candidate is the true object (identity_right = 1), negative when
// the object is not enrolled or another object won. Logistic regression by Newton's method with an L2 penalty on
// the standardised weights; every (file, occlusion level) group weighs the same, and within it the positives
// and the negatives weigh the same, so that no noise model or level dominates. The threshold is the lowest
// probability at which the unknown objects of the training files are rejected at --unknown-rejection.
// It prints, per file and level, the share of enrolled rows accepted as the right object and of unknown rows
// rejected, for the training files and for the --validate files (which the fit never sees).
#include "cli_common.hpp"

#include "objrec/acceptance.hpp"
#include "objrec/config.hpp"
#include "objrec/error.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

using objrec::Error;
using objrec::ErrorCode;

struct Row {
  std::string file, level;
  bool enrolled = false;    ///< the true object is enrolled
  bool positive = false;    ///< the best candidate is the true object
  objrec::AcceptanceVector x{};
};

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) { out.push_back(cell); cell.clear(); }
    else cell += c;
  }
  out.push_back(cell);
  return out;
}

std::vector<Row> readEvidence(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::NotFound, "cannot read evidence file " + path);
  std::string line;
  if (!std::getline(in, line)) throw Error(ErrorCode::InvalidInput, path + " is empty (expected objrec-eval --evidence output)");
  const std::vector<std::string> header = splitCsv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* need : {"level", "object", "identity_right", "cluster_size", "cluster_explained", "residual_m",
                           "noise_m", "explained", "unobserved", "contradicted", "occluded", "free_space", "margin"})
    if (!col.count(need)) throw Error(ErrorCode::InvalidInput, path + ": no column '" + need + "' (expected objrec-eval --evidence output)");
  // Files written before the column existed: the feature is 0 throughout (and its weight then stays 0).
  const bool has_silhouette = col.count("unobserved_silhouette") > 0;
  if (!has_silhouette)
    std::cerr << "objrec-fit-acceptance: " << path << " has no column 'unobserved_silhouette': its silhouette feature is 0\n";
  const bool has_fitness = col.count("fitness") > 0;
  if (!has_fitness)
    std::cerr << "objrec-fit-acceptance: " << path << " has no column 'fitness': its seed_fit feature is that of a fitness of 0\n";
  // Files written before seen_fitness existed: their views' viewpoints were not used, which is the fitness.
  const bool has_seen = col.count("seen_fitness") > 0;
  if (!has_seen && has_fitness)
    std::cerr << "objrec-fit-acceptance: " << path << " has no column 'seen_fitness': its seen_fit feature is that of the fitness\n";
  std::vector<Row> rows;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() < header.size()) throw Error(ErrorCode::InvalidInput, path + ":" + std::to_string(line_no) + ": too few columns");
    const auto num = [&](const char* name) {
      try {
        return std::stod(f[col.at(name)]);
      } catch (const std::exception&) {
        throw Error(ErrorCode::InvalidInput, path + ":" + std::to_string(line_no) + ": column " + name + " is not a number");
      }
    };
    objrec::Evidence e;
    e.cluster_explained = num("cluster_explained");
    e.residual_m = num("residual_m");
    e.noise_m = num("noise_m");
    e.explained = num("explained");
    e.occluded = num("occluded");
    e.contradicted = num("contradicted");
    e.unobserved = num("unobserved");
    e.free_space = num("free_space");
    e.margin = num("margin");
    if (has_silhouette) e.unobserved_silhouette = num("unobserved_silhouette");
    e.seen_fitness = has_seen ? num("seen_fitness") : has_fitness ? num("fitness") : 0.0;
    Row r;
    r.file = path;
    r.level = f[col.at("level")];
    r.enrolled = f[col.at("object")] != "unknown";
    r.positive = f[col.at("identity_right")] == "1";
    r.x = objrec::acceptanceFeatures(e, std::size_t(std::max(1.0, num("cluster_size"))), has_fitness ? num("fitness") : 0.0);
    rows.push_back(r);
  }
  if (rows.empty()) throw Error(ErrorCode::InvalidInput, path + " holds no rows");
  return rows;
}

struct Fit {
  objrec::AcceptanceParams params;
  double threshold = 0.5;
};

double probability(const Fit& fit, const Row& r) { return objrec::acceptanceProbability(fit.params, r.x); }

Fit fitLogistic(std::vector<Row> rows, double l2, const std::vector<bool>& use) {
  constexpr int d = int(objrec::kAcceptanceFeatures);
  // A feature left out is held at 0, so its weight stays 0.
  for (Row& r : rows)
    for (int k = 0; k < d; ++k)
      if (!use[std::size_t(k)]) r.x[std::size_t(k)] = 0;
  // Standardise, so that the penalty treats every feature alike; map back at the end.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(d), sd = Eigen::VectorXd::Zero(d);
  for (const Row& r : rows)
    for (int k = 0; k < d; ++k) mean[k] += r.x[std::size_t(k)];
  mean /= double(rows.size());
  for (const Row& r : rows)
    for (int k = 0; k < d; ++k) sd[k] += std::pow(r.x[std::size_t(k)] - mean[k], 2);
  for (int k = 0; k < d; ++k) sd[k] = std::max(1e-9, std::sqrt(sd[k] / double(rows.size())));
  // Weights: every (file, level) group 1, split evenly between its positives and its negatives.
  std::map<std::string, std::pair<int, int>> counts;
  for (const Row& r : rows) (r.positive ? counts[r.file + "|" + r.level].first : counts[r.file + "|" + r.level].second)++;
  Eigen::MatrixXd X(rows.size(), d + 1);
  Eigen::VectorXd y(rows.size()), w(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    X(Eigen::Index(i), 0) = 1.0;
    for (int k = 0; k < d; ++k) X(Eigen::Index(i), k + 1) = (rows[i].x[std::size_t(k)] - mean[k]) / sd[k];
    y[Eigen::Index(i)] = rows[i].positive ? 1.0 : 0.0;
    const auto& [pos, neg] = counts[rows[i].file + "|" + rows[i].level];
    const int both = (pos > 0) + (neg > 0);
    w[Eigen::Index(i)] = 1.0 / double(both) / double(rows[i].positive ? pos : neg);
  }
  w *= double(rows.size()) / w.sum();
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(d + 1);
  Eigen::MatrixXd penalty = Eigen::MatrixXd::Identity(d + 1, d + 1) * l2 * double(rows.size());
  penalty(0, 0) = 0;
  for (int it = 0; it < 100; ++it) {
    const Eigen::VectorXd z = X * beta;
    Eigen::VectorXd p(z.size()), s(z.size());
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      p[i] = 1.0 / (1.0 + std::exp(-std::clamp(z[i], -50.0, 50.0)));
      s[i] = w[i] * std::max(p[i] * (1 - p[i]), 1e-9);
    }
    const Eigen::VectorXd g = X.transpose() * (w.cwiseProduct(p - y)) + penalty * beta;
    const Eigen::MatrixXd H = X.transpose() * s.asDiagonal() * X + penalty;
    const Eigen::VectorXd step = H.ldlt().solve(g);
    beta -= step;
    if (step.norm() < 1e-10) break;
  }
  Fit fit;
  fit.params.bias = beta[0];
  for (int k = 0; k < d; ++k) {
    fit.params.weights[std::size_t(k)] = beta[k + 1] / sd[k];
    fit.params.bias -= beta[k + 1] * mean[k] / sd[k];
  }
  return fit;
}

// The lowest threshold at which at least `share` of the unknown rows fall below it.
double thresholdFor(const Fit& fit, const std::vector<Row>& rows, double share) {
  std::vector<double> unknown;
  for (const Row& r : rows)
    if (!r.enrolled) unknown.push_back(probability(fit, r));
  if (unknown.empty()) return 0.5;
  std::sort(unknown.begin(), unknown.end());
  const std::size_t need = std::size_t(std::ceil(share * double(unknown.size()) - 1e-9));
  if (need == 0) return unknown.front();
  if (need >= unknown.size()) return std::nextafter(unknown.back(), 2.0);
  return 0.5 * (unknown[need - 1] + unknown[need]);
}

void report(const char* what, const Fit& fit, const std::vector<Row>& rows) {
  std::map<std::pair<std::string, std::string>, std::array<int, 4>> by;  // enrolled, accepted right, unknown, rejected
  for (const Row& r : rows) {
    auto& c = by[{r.file, r.level}];
    const bool accepted = probability(fit, r) >= fit.threshold;
    if (r.enrolled) {
      ++c[0];
      c[1] += (accepted && r.positive) ? 1 : 0;
    } else {
      ++c[2];
      c[3] += accepted ? 0 : 1;
    }
  }
  for (const auto& [key, c] : by) {
    std::printf("%-9s %-50s %-10s right accepted %5.1f %% (%d)  unknown rejected %5.1f %% (%d)\n", what,
                key.first.c_str(), key.second.c_str(), c[0] ? 100.0 * c[1] / c[0] : 0.0, c[0],
                c[2] ? 100.0 * c[3] / c[2] : 0.0, c[2]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  objrec::cli::setupLogging("objrec-fit-acceptance");
  CLI::App app{"objrec-fit-acceptance: fit the acceptance model to objrec-eval --evidence files"};
  app.footer(objrec::cli::exitCodeHelp());
  std::vector<std::string> train, validate;
  double unknown_rejection = 0.97, l2 = 0.01;
  std::string config_in, write, features;
  app.add_option("--evidence", train, "evidence CSV to fit on (objrec-eval --evidence); repeat for several")->required();
  app.add_option("--validate", validate, "evidence CSV to report on only (never fitted)");
  app.add_option("--unknown-rejection", unknown_rejection, "share of the training files' unknown rows to reject")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--l2", l2, "L2 penalty on the standardised weights, per row")->check(CLI::Range(0.0, 100.0));
  app.add_option("--features", features, "comma-separated features to use (default: all of them; names as the "
                 "w_ keys without the prefix)");
  app.add_option("--config", config_in, "config to start from (default: the documented defaults)");
  app.add_option("--write", write, "write the config with the fitted model (decide_by: calibrated) to this file");
  return objrec::cli::run(app, argc, argv, [&]() -> int {
    std::vector<bool> use(objrec::kAcceptanceFeatures, features.empty());
    for (const std::string& name : objrec::cli::splitList(features)) {
      std::size_t k = 0;
      while (k < objrec::kAcceptanceFeatures && name != objrec::acceptanceFeatureNames()[k]) ++k;
      if (k == objrec::kAcceptanceFeatures) throw Error(ErrorCode::InvalidInput, "--features: unknown feature '" + name + "'");
      use[k] = true;
    }
    std::vector<Row> rows, held;
    for (const auto& f : train)
      for (Row& r : readEvidence(f)) rows.push_back(std::move(r));
    for (const auto& f : validate)
      for (Row& r : readEvidence(f)) held.push_back(std::move(r));
    // Refit without any feature whose weight comes out with the wrong sign (acceptanceFeatureSigns).
    Fit fit;
    for (;;) {
      fit = fitLogistic(rows, l2, use);
      bool dropped = false;
      for (std::size_t k = 0; k < objrec::kAcceptanceFeatures; ++k) {
        const int sign = objrec::acceptanceFeatureSigns()[k];
        if (use[k] && sign != 0 && fit.params.weights[k] * sign < 0) {
          std::printf("dropped %s: its weight %.4g has the wrong sign\n", objrec::acceptanceFeatureNames()[k], fit.params.weights[k]);
          use[k] = false;
          dropped = true;
        }
      }
      if (!dropped) break;
    }
    fit.threshold = thresholdFor(fit, rows, unknown_rejection);
    report("train", fit, rows);
    if (!held.empty()) report("validate", fit, held);
    objrec::Config config = objrec::cli::loadConfigOrDefaults(config_in);
    config.recognition.acceptance = fit.params;
    config.recognition.scoring.decide_by = objrec::ScoreKind::Calibrated;
    config.recognition.scoring.accept_threshold = float(fit.threshold);
    objrec::validateConfig(config);
    std::printf("acceptance model (threshold %.4f):\n  bias %.6g\n", fit.threshold, fit.params.bias);
    for (std::size_t k = 0; k < objrec::kAcceptanceFeatures; ++k)
      std::printf("  w_%-10s %.6g\n", objrec::acceptanceFeatureNames()[k], fit.params.weights[k]);
    if (!write.empty()) {
      std::ofstream out(write);
      out << objrec::configToYaml(config, true);
      if (!out) throw Error(ErrorCode::Io, "cannot write " + write);
      std::printf("wrote %s\n", write.c_str());
    }
    return 0;
  });
}
