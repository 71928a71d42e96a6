// Poses JSONL (issue 4 scope 4): final poses predicted directly, for point-cloud methods
// that skip the action language (Manual-PA style), one assembly per line:
//   {"assembly": "synth-0-000003", "poses": {"Part_0": [tx, ty, tz, rx, ry, rz], ...}}
// Other keys are ignored. A bad line becomes a record with `error` set, naming the file,
// the line and the field; it never stops the batch. Whether the parts exist is checked
// against the dataset later (metrics/eval_inputs.hpp).
#pragma once

#include <istream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/pose.hpp"

namespace cadmate {

// |component| above this is rejected: larger values are no pose of a 10-unit assembly and
// would overflow the float clouds.
constexpr double kMaxPoseComponent = 1e6;

struct PoseRecord {
    size_t line = 0;  // 1-based
    std::string assembly;
    std::vector<std::pair<std::string, Pose>> poses;  // sorted by part id (as a JSON object is read)
    std::string error;                                // non-empty: the line is not scored
};

PoseRecord parse_pose_line(std::string_view line, size_t line_no, const std::string& source);
std::vector<PoseRecord> read_poses(std::istream& in, const std::string& source);  // skips blank lines
std::vector<PoseRecord> read_poses_file(const std::string& path);                  // throws DataError if unreadable

}  // namespace cadmate
