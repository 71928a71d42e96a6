// Frame selection along the dense sweep schedule (see the header). The per-action pose
// count is sweep.cpp's: n = max(1, ceil(action_displacement_bound / step)), s = k / n.
#include "render/sweep_frames.hpp"

#include <cmath>

#include "sweep/sweep.hpp"

namespace cadmate {

std::vector<Pose> state_after_move(const Execution& ex, size_t m) {
    const ExecutedMove& mv = ex.moves.at(m);
    std::vector<Pose> w = mv.world;
    Pose p = mv.start;
    for (const Action& a : mv.actions) p = add(p, a);
    w[size_t(mv.part)] = p;
    return w;
}

std::vector<SweepFrame> sweep_frames(const Execution& ex, const std::vector<double>& radius, double step, size_t every,
                                     const std::vector<TurnCollision>* contacts, size_t* dense_poses) {
    std::vector<SweepFrame> frames;
    if (every == 0) every = 1;
    size_t index = 0;
    for (size_t m = 0; m < ex.moves.size(); ++m) {
        const ExecutedMove& mv = ex.moves[m];
        std::optional<Contact> contact;
        if (contacts && m < contacts->size() && (*contacts)[m].collided) contact = (*contacts)[m].contact;
        bool contact_done = !contact;
        auto frame = [&](size_t ai, double s, const Pose& start, bool is_contact) {
            SweepFrame f;
            f.move = m, f.action = ai, f.s = s, f.pose_index = index, f.contact = is_contact;
            f.world = mv.world;
            f.world[size_t(mv.part)] = lerp_action(start, mv.actions[ai], s);
            frames.push_back(std::move(f));
        };
        Pose start = mv.start;
        const double r = size_t(mv.part) < radius.size() ? radius[size_t(mv.part)] : 0.0;
        for (size_t ai = 0; ai < mv.actions.size(); ++ai) {
            const Action& act = mv.actions[ai];
            const size_t n = std::max<size_t>(1, size_t(std::ceil(action_displacement_bound(act, r) / step)));
            for (size_t k = ai == 0 ? 0 : 1; k <= n; ++k, ++index) {
                const double s = double(k) / double(n);
                const bool last = ai + 1 == mv.actions.size() && k == n;
                // The sweep reports contacts at its own scheduled poses; a contact from
                // another step gets its own frame at its exact s, in order.
                bool here = false;
                if (!contact_done && contact->action == ai && contact->s <= s + 1e-12) {
                    if (std::abs(contact->s - s) > 1e-9) frame(ai, contact->s, start, true);
                    else here = true;
                    contact_done = true;
                }
                if (here || index % every == 0 || last) frame(ai, s, start, here);
            }
            start = add(start, act);
        }
    }
    if (dense_poses) *dense_poses = index;
    return frames;
}

}  // namespace cadmate
