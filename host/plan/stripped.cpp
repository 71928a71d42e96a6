#include "plan/stripped.hpp"

namespace cadmate::plan {

Assembly stripped(Assembly a) {
    a.has_order = false;
    a.order.clear();
    for (Part& p : a.parts) {
        p.has_trajectory = false;
        p.trajectory.clear();
        p.initial_pose = p.final_pose;
    }
    return a;
}

}  // namespace cadmate::plan
