#include "objrec/acceptance.hpp"

#include <algorithm>
#include <cmath>

namespace objrec {

const std::array<const char*, kAcceptanceFeatures>& acceptanceFeatureNames() {
  static const std::array<const char*, kAcceptanceFeatures> names{"fit", "surface", "unobserved", "free_space",
                                                                  "residual", "margin", "size", "silhouette",
                                                                  "seed_fit", "seen_fit"};
  return names;
}

const std::array<int, kAcceptanceFeatures>& acceptanceFeatureSigns() {
  static const std::array<int, kAcceptanceFeatures> signs{+1, +1, -1, +1, -1, +1, +1, -1, +1, +1};
  return signs;
}

AcceptanceVector acceptanceFeatures(const Evidence& e, std::size_t cluster_size, double fitness) {
  // Shares near 1 matter most (0.99 against 0.95 is the difference between a known and a look-alike): log-odds
  // like transforms spread them; the 0.02 keeps them finite.
  const auto near_one = [](double share) { return -std::log(1.02 - std::clamp(share, 0.0, 1.0)); };
  return {near_one(e.cluster_explained),
          near_one(e.explained),
          std::clamp(e.unobserved, 0.0, 1.0),
          near_one(e.free_space),
          // Nothing explained: no residual to speak of, so the worst one.
          e.cluster_explained <= 0 ? 10.0 : e.noise_m > 1e-5 ? std::min(e.residual_m / e.noise_m, 10.0) : 1.0,
          std::clamp(e.margin, -1.0, 1.0),
          std::log10(double(std::max<std::size_t>(cluster_size, 1))),
          std::clamp(e.unobserved_silhouette, 0.0, 1.0),
          near_one(fitness),
          near_one(e.seen_fitness)};
}

double acceptanceProbability(const AcceptanceParams& params, const AcceptanceVector& x) {
  double z = params.bias;
  for (std::size_t i = 0; i < kAcceptanceFeatures; ++i) z += params.weights[i] * x[i];
  return 1.0 / (1.0 + std::exp(-std::clamp(z, -50.0, 50.0)));
}

}  // namespace objrec
