// Ready-made dataset specs, so that the demo, the tests and the benchmark do not need to know every option.
//
// | preset         | enrolled objects x views               | isolated queries (unknown) | scenes | time, 2 busy cores |
// | demo           | 6 catalogue x 6                        | 12 (2, from 1 object)      | 2      | 1-3 s              |
// | test-small     | 3 catalogue x 4 (2 frames)             | 8 (2, from 1 object)       | 2      | ~0.5 s             |
// | benchmark      | 12 catalogue (+12 meshes) x 8          | 400 (60, from 4 objects)   | 0      | 2-4 s              |
// | benchmark-1000 | 128 variants (or 112 + 12 meshes) x 8  | 500 (75, from 4 objects)   | 0      | 25-40 s            |
// | scenes         | the benchmark's 12 x 8                 | 0                          | 40     | 5-8 s              |
// | near-confusers | the benchmark's 12 x 8                 | 60 (60: the cup)           | 0      | 1-2 s              |
// Times measured with `objrec-datagen --preset NAME [--meshes DIR] --out DIR` (Release build); see README.md.
#pragma once

#include "objrec/datagen/dataset.hpp"

#include <string>
#include <vector>

namespace objrec::datagen {

std::vector<std::string> presetNames();

/// The spec of preset `name`. `meshes_dir` (fetch-meshes.sh output; may be empty) adds real meshes to the benchmark
/// presets where they exist there; the other presets ignore it. Throws Error(InvalidInput) for an unknown preset.
DatasetSpec presetSpec(const std::string& name, const std::string& meshes_dir = "");

}  // namespace objrec::datagen
