// An assembly as the planner is given it when it ships no trajectories: no order, no
// trajectories, every part at rest where it ends (initial = final). The tests and
// bench/plan_rate plan such copies of assemblies that do ship trajectories.
#pragma once

#include "data/assembly.hpp"

namespace cadmate::plan {

Assembly stripped(Assembly a);

}  // namespace cadmate::plan
