// `cadmate eval --points-out DIR`: the normalised clouds the metrics used, as vertex-only
// PLY (binary little endian, float x y z), DIR/<assembly>/<part>.pred.ply and
// DIR/<assembly>/<part>.gt.ply, so the numbers can be re-checked with any other tool.
#pragma once

#include <string>

#include "data/assembly.hpp"
#include "metrics/evaluate.hpp"

namespace cadmate {

// Throws DataError naming the file when one cannot be written, or when an assembly id
// would leave DIR (absolute, or with a ".." component).
void write_cloud_ply(const std::string& path, const Cloud& cloud);
void write_eval_points(const std::string& dir, const Dataset& dataset, const EvalReport& report,
                       const EvalOptions& options);

}  // namespace cadmate
