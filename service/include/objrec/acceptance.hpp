// The acceptance model: whether a cluster's best candidate is the right object, as a calibrated probability from
// what was measured of its pose (Evidence), by a logistic regression whose coefficients live in the config
// (AcceptanceParams) and are refitted by objrec-fit-acceptance from objrec-eval's --evidence files.
//
// Why a model and not one score: the seed's fitness alone cannot tell a small cluster that fits inside a larger
// wrong model from the right one, and coverage counts a hidden third of a known object against it. Several
// measurements together separate "an occluded known object" from "another object"; their weights are fitted on
// generated data of several noise models and checked on data of other objects and sensors.
#pragma once

#include "objrec/params.hpp"
#include "objrec/result.hpp"

#include <array>
#include <cstddef>

namespace objrec {

/// The model's inputs, each a function of Evidence and the cluster's size (see acceptanceFeatures):
///   fit          -ln(1.02 - cluster_explained)  cluster points on the model's surface (1 -> 3.9, 0.9 -> 2.1)
///   surface      -ln(1.02 - explained)          visible model surface that the cluster explains
///   unobserved   unobserved                     visible model surface with no return in its direction
///   free_space   -ln(1.02 - free_space)         explained / (explained + contradicted)
///   residual     residual_m / noise_m           how tightly the explained points lie, in noise sigmas (10 if none)
///   margin       margin                         identity-score lead over the next object (AcceptanceParams::lone_margin if none was scored)
///   size         log10(cluster points)
///   silhouette   unobserved_silhouette          unobserved surface beyond the cluster's silhouette (not a cut)
///   seed_fit     -ln(1.02 - fitness)            the seed's fitness (cluster points within verification.inlier_distance)
///   seen_fit     -ln(1.02 - seen_fitness)       the same over the cluster points some model view could have seen
constexpr std::size_t kAcceptanceFeatures = 10;
using AcceptanceVector = std::array<double, kAcceptanceFeatures>;

/// Names of the features, in order (also the config keys of their weights, prefixed "w_").
const std::array<const char*, kAcceptanceFeatures>& acceptanceFeatureNames();

/// The sign each weight must have for the model to make sense beyond the data it was fitted on (+1: more of it is
/// evidence for the object, -1: against it, 0: either); objrec-fit-acceptance drops a feature whose fitted weight
/// has the wrong sign. Without this, a cluster unlike any in the tuning sets (nothing explained, so no residual)
/// could score high on the intercept alone.
const std::array<int, kAcceptanceFeatures>& acceptanceFeatureSigns();

/// `fitness` is the seed's fitness of the same pose (CandidateScore::fitness). Unlike cluster_explained, its inlier
/// distance is a constant, not scaled from the measured noise, so a noise model unlike the tuning sets' moves it less.
AcceptanceVector acceptanceFeatures(const Evidence& evidence, std::size_t cluster_size, double fitness);

/// sigma(bias + weights . features): the probability that the candidate is the right object.
double acceptanceProbability(const AcceptanceParams& params, const AcceptanceVector& features);

}  // namespace objrec
