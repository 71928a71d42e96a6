#include "rollout/turn_prompt.hpp"

namespace cadmate::rollout {

std::vector<Pose> initial_poses(const Assembly& a) {
    std::vector<Pose> initial;
    for (const Part& p : a.parts) initial.push_back(p.initial_pose);
    return initial;
}

model::Segments first_input(const Assembly& a, StateViews* views, bool think) {
    model::PromptPart fixed;
    std::vector<model::PromptPart> movable;
    const std::vector<Pose> initial = initial_poses(a);
    for (const Part& p : a.parts) {
        if (p.id == a.base) fixed = {p.id, p.initial_pose};
        else movable.push_back({p.id, p.initial_pose});
    }
    model::Segments user;
    if (views) {
        const model::StateImages v = views->views(a, initial);
        user = model::cot_first_user(fixed, movable, views->reference(a), &v);
    } else {
        user = model::cot_first_user(fixed, movable);
    }
    return model::cot_first_input(model::cot_system_message(views != nullptr), user, think);
}

model::CotState cot_state(const Conversation& c) {
    const Assembly& a = c.assembly();
    model::CotState s;
    // Assembled parts in the order they were placed (the order the model built them).
    for (const ExecutedMove& mv : c.execution().moves) {
        const size_t p = size_t(mv.part);
        s.assembled.push_back({a.parts[p].id, c.poses()[p]});
    }
    for (size_t i = 0; i < a.parts.size(); ++i) {
        if (a.parts[i].id == a.base) s.fixed = {a.parts[i].id, c.poses()[i]};
        else if (!c.placed(i)) s.remaining.push_back({a.parts[i].id, c.poses()[i]});
    }
    return s;
}

model::Segments next_input(const Conversation& c, StateViews* views, bool close_assistant, bool think) {
    model::Segments user;
    if (views) {
        const model::StateImages v = views->views(c.assembly(), c.poses());
        user = model::cot_next_user(cot_state(c), &v);
    } else {
        user = model::cot_next_user(cot_state(c));
    }
    return model::cot_next_input(user, close_assistant, think);
}

}  // namespace cadmate::rollout
