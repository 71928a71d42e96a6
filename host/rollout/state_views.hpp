// The vision-mode hook of the rollout loop: the images each user message shows. The loop
// asks for the reference image once per assembly (turn 1) and for the three standard views
// of every state it shows (turn 1: the initial state; turn t+1: the state after turn t).
// rendered_views.hpp has the implementation over host/render (SPEC 8).
#pragma once

#include <memory>
#include <vector>

#include "data/assembly.hpp"
#include "model/generate/cot_prompt.hpp"

namespace cadmate::rollout {

// A state whose views a turn will ask for.
struct StateRequest {
    const Assembly* assembly = nullptr;
    std::vector<Pose> poses;
};

class StateViews {
public:
    virtual ~StateViews() = default;
    // The states the next views() calls will ask for (a turn's, all conversations at once):
    // an implementation may draw them now, in parallel, instead of one by one later. The
    // images views() returns are the same either way.
    virtual void prefetch(const std::vector<StateRequest>& states) { (void)states; }
    // The assembled design (ground-truth final poses).
    virtual std::shared_ptr<const model::RgbImage> reference(const Assembly& a) = 0;
    // Views 0, 1, 2 = azimuth 45, 135, 315 degrees of the parts at `poses` (parallel to
    // Assembly::parts).
    virtual model::StateImages views(const Assembly& a, const std::vector<Pose>& poses) = 0;
};

}  // namespace cadmate::rollout
