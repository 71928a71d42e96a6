// The point cloud type of the metrics (SPEC 7): float xyz, the precision the dataset meshes
// store and a GPU port will use; every sum over a cloud accumulates in double.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace cadmate {

using Cloud = std::vector<Eigen::Vector3f>;

}  // namespace cadmate
