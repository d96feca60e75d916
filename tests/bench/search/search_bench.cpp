// objrec-bench-search: for each descriptor search of the pipeline, the exact search (a vectorised scan of the
// rows), nanoflann's exact k-d tree and FLANN's hierarchical k-means tree at several check counts, in the same
// run: time per query and recall of the exact k nearest rows.
//
// The rows are a model database's own FPFH signatures (first radius). Views alternate between the index and the
// queries, so that no query row is in the index:
//   votes            every indexed view's keypoints in one index (the shortlist's votes), k = vote_neighbours;
//   correspondences  one view's keypoints per index (RANSAC), k = feature_neighbours, every (query view, index
//                    view) pair of the same object;
//   global           one row per view (the shortlist's global descriptor), k = all views.
#include "objrec/config.hpp"
#include "objrec/features.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/search.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <vector>

using namespace objrec;

namespace {

struct Rows {
  std::vector<float> values;
  int dim = 0;
  std::size_t size() const { return dim ? values.size() / std::size_t(dim) : 0; }
  const float* row(std::size_t i) const { return values.data() + i * std::size_t(dim); }
};

/// At most `cap` rows of `r`, evenly spread.
Rows thinned(const Rows& r, std::size_t cap) {
  if (r.size() <= cap || cap == 0) return r;
  Rows out{{}, r.dim};
  for (std::size_t i = 0; i < cap; ++i) {
    const float* row = r.row(r.size() * i / cap);
    out.values.insert(out.values.end(), row, row + r.dim);
  }
  return out;
}

struct Figures {
  double us_per_query = 0;
  double recall = 0;  ///< share of the exact k nearest rows found
};

/// Queries every row of `queries` against an index over `index` rows; recall against `exact` answers.
Figures run(const Rows& index, const Rows& queries, int k, const FeatureSearch& search,
            std::vector<std::vector<std::uint32_t>>* exact_out, const std::vector<std::vector<std::uint32_t>>* exact) {
  const FeatureIndex fi(index.values, index.dim, search);
  std::vector<std::uint32_t> nn(static_cast<std::size_t>(k));
  std::vector<float> d2(static_cast<std::size_t>(k));
  std::size_t found_true = 0, wanted = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t q = 0; q < queries.size(); ++q) {
    const int got = fi.knn(queries.row(q), k, nn.data(), d2.data());
    if (exact_out) exact_out->emplace_back(nn.begin(), nn.begin() + got);
    if (exact) {
      const auto& truth = (*exact)[q];
      const std::set<std::uint32_t> mine(nn.begin(), nn.begin() + got);
      for (std::uint32_t t : truth) found_true += mine.count(t);
      wanted += truth.size();
    }
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  Figures f;
  f.us_per_query = queries.size() ? us / double(queries.size()) : 0;
  f.recall = wanted ? double(found_true) / double(wanted) : 1.0;
  return f;
}

/// The exact scan given all queries at once (as RANSAC's correspondences ask, four per pass over the rows); recall
/// against the one-at-a-time answers, which it must match (1.000).
Figures runBatched(const Rows& index, const Rows& queries, int k, const std::vector<std::vector<std::uint32_t>>& exact) {
  const FeatureIndex fi(index.values, index.dim);
  const std::size_t kk = std::size_t(k);
  std::vector<std::uint32_t> nn(queries.size() * kk);
  std::vector<float> d2(queries.size() * kk);
  std::vector<int> found(queries.size());
  const auto t0 = std::chrono::steady_clock::now();
  if (queries.size()) fi.knn(queries.row(0), queries.size(), k, nn.data(), d2.data(), found.data());
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  std::size_t same = 0, wanted = 0;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    const auto& truth = exact[q];
    for (std::size_t j = 0; j < truth.size(); ++j) same += int(j) < found[q] && nn[q * kk + j] == truth[j];
    wanted += truth.size();
  }
  Figures f;
  f.us_per_query = queries.size() ? us / double(queries.size()) : 0;
  f.recall = wanted ? double(same) / double(wanted) : 1.0;
  return f;
}

void report(const char* use, std::size_t index_rows, std::size_t queries, int k, const Figures& exact,
            const Figures& batched, const Figures& tree, const std::vector<std::pair<int, Figures>>& approx) {
  std::printf("%-16s index %7zu rows, %6zu queries, k %3d | exact %8.1f us/query, batched %6.1f us (same %.3f) | "
              "k-d tree %7.1f us (%.1fx) recall %.3f",
              use, index_rows, queries, k, exact.us_per_query, batched.us_per_query, batched.recall, tree.us_per_query,
              exact.us_per_query / tree.us_per_query, tree.recall);
  for (const auto& [checks, f] : approx)
    std::printf(" | checks %3d: %7.1f us (%.1fx) recall %.3f", checks, f.us_per_query, exact.us_per_query / f.us_per_query,
                f.recall);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-bench-search: the exact scan against nanoflann's k-d tree and FLANN's hierarchical k-means tree, same run"};
  std::string db, config_path;
  std::vector<int> checks{16, 32, 64, 128};
  int branching = 32;
  app.add_option("--db", db, "model database file")->required();
  app.add_option("--config", config_path, "YAML config (default: the documented defaults)");
  app.add_option("--checks", checks, "FLANN check counts to try");
  app.add_option("--branching", branching, "FLANN k-means tree branching");
  std::size_t max_queries = 5000;
  app.add_option("--max-queries", max_queries, "query rows per use at most (evenly spread)");
  CLI11_PARSE(app, argc, argv);

  const Config config = config_path.empty() ? Config{} : loadConfig(config_path);
  const auto lib = loadModelLibrary(db, config.recognition);
  const RecognitionParams& rp = config.recognition;
  std::printf("database %s: %zu objects, %zu views\n", db.c_str(), lib->objects().size(), lib->views().size());

  auto timed = [&](const char* use, const Rows& index, const Rows& queries, int k) {
    std::vector<std::vector<std::uint32_t>> truth;
    const Figures exact = run(index, queries, k, FeatureSearch{}, &truth, nullptr);
    const Figures batched = runBatched(index, queries, k, truth);
    FeatureSearch by_tree;
    by_tree.scan = false;
    const Figures tree = run(index, queries, k, by_tree, nullptr, &truth);
    std::vector<std::pair<int, Figures>> approx;
    for (int c : checks) {
      FeatureSearch s;
      s.approximate = true;
      s.branching = branching;
      s.checks = c;
      approx.emplace_back(c, run(index, queries, k, s, nullptr, &truth));
    }
    report(use, index.size(), queries.size(), k, exact, batched, tree, approx);
  };

  // Votes: even views indexed, odd views query.
  Rows vote_index{{}, kFpfhSize}, vote_queries{{}, kFpfhSize};
  for (const auto& o : lib->objects())
    for (std::size_t v = 0; v < o->views.size(); ++v) {
      if (o->views[v]->data.fpfh.empty()) continue;
      const FpfhSet& set = o->views[v]->data.fpfh.front();
      (v % 2 == 0 ? vote_index : vote_queries).values.insert((v % 2 == 0 ? vote_index : vote_queries).values.end(),
                                                             set.values.begin(), set.values.end());
    }
  // The index as the library builds it: each view's keypoints thinned to vote_view_keypoints.
  {
    Rows thinned_index{{}, kFpfhSize};
    for (const auto& o : lib->objects())
      for (std::size_t v = 0; v < o->views.size(); v += 2) {
        if (o->views[v]->data.fpfh.empty()) continue;
        const FpfhSet& set = o->views[v]->data.fpfh.front();
        const Rows all{set.values, kFpfhSize};
        const Rows t = thinned(all, rp.shortlist.vote_view_keypoints > 0 ? std::size_t(rp.shortlist.vote_view_keypoints) : 0);
        thinned_index.values.insert(thinned_index.values.end(), t.values.begin(), t.values.end());
      }
    vote_index = std::move(thinned_index);
  }
  timed("votes", vote_index, thinned(vote_queries, max_queries), rp.shortlist.vote_neighbours);

  // Correspondences: per object, each odd view against each even view; times and recall are pooled by running
  // the pairs one after the other through the same figures.
  {
    std::vector<std::vector<std::uint32_t>> truth_all;
    double exact_us = 0, batched_us = 0, batched_same = 0, tree_us = 0, tree_found = 0, n_queries = 0;
    std::vector<double> approx_us(checks.size(), 0), found(checks.size(), 0);
    double wanted = 0, index_rows = 0, pairs = 0;
    const int k = rp.ransac.feature_neighbours;
    for (const auto& o : lib->objects())
      for (std::size_t a = 1; a < o->views.size(); a += 2)
        for (std::size_t b = 0; b < o->views.size(); b += 2) {
          if (o->views[a]->data.fpfh.empty() || o->views[b]->data.fpfh.empty()) continue;
          if (n_queries >= 4.0 * double(max_queries)) break;  // enough pairs for the figures
          const FpfhSet& qa = o->views[a]->data.fpfh.front();
          const FpfhSet& ib = o->views[b]->data.fpfh.front();
          const Rows index{ib.values, kFpfhSize}, queries{qa.values, kFpfhSize};
          std::vector<std::vector<std::uint32_t>> truth;
          const Figures e = run(index, queries, k, FeatureSearch{}, &truth, nullptr);
          exact_us += e.us_per_query * double(queries.size());
          const Figures bt = runBatched(index, queries, k, truth);
          batched_us += bt.us_per_query * double(queries.size());
          FeatureSearch by_tree;
          by_tree.scan = false;
          const Figures t = run(index, queries, k, by_tree, nullptr, &truth);
          tree_us += t.us_per_query * double(queries.size());
          n_queries += double(queries.size());
          index_rows += double(index.size());
          pairs += 1;
          double pair_wanted = 0;
          for (const auto& t : truth) pair_wanted += double(t.size());
          wanted += pair_wanted;
          tree_found += t.recall * pair_wanted;
          batched_same += bt.recall * pair_wanted;
          for (std::size_t c = 0; c < checks.size(); ++c) {
            FeatureSearch s;
            s.approximate = true;
            s.branching = branching;
            s.checks = checks[c];
            const Figures f = run(index, queries, k, s, nullptr, &truth);
            approx_us[c] += f.us_per_query * double(queries.size());
            double t_total = 0;
            for (const auto& t : truth) t_total += double(t.size());
            found[c] += f.recall * t_total;
          }
        }
    if (n_queries > 0) {
      Figures exact{exact_us / n_queries, 1.0}, batched{batched_us / n_queries, batched_same / wanted},
          tree{tree_us / n_queries, tree_found / wanted};
      std::vector<std::pair<int, Figures>> approx;
      for (std::size_t c = 0; c < checks.size(); ++c) approx.emplace_back(checks[c], Figures{approx_us[c] / n_queries, found[c] / wanted});
      report("correspondences", std::size_t(index_rows / pairs), std::size_t(n_queries), k, exact, batched, tree, approx);
    }
  }

  // Global descriptors: even views indexed, odd views query, every view wanted (the shortlist ranks them all).
  {
    const int dim = globalDescriptorSize(rp.features.fpfh_radii.size());
    Rows index{{}, dim}, queries{{}, dim};
    std::size_t i = 0;
    for (const auto& v : lib->views()) {
      Rows& r = (i++ % 2 == 0) ? index : queries;
      r.values.insert(r.values.end(), v->data.global_descriptor.begin(), v->data.global_descriptor.end());
    }
    timed("global", index, queries, int(index.size()));
  }
  return 0;
}
