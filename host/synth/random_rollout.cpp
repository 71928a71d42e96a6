#include "synth/random_rollout.hpp"

#include "parse/action_parser.hpp"

namespace cadmate {

Execution random_rollout(const Assembly& a, Rng& rng) {
    std::vector<size_t> order;
    for (size_t j = 0; j < a.parts.size(); ++j)
        if (a.parts[j].id != a.base) order.push_back(j);
    rng.shuffle(order);
    const double scales[] = {0.02, 0.05, 0.1, 0.3};
    const double scale = scales[rng.integer(0, 3)];
    ParsedResponse r;
    r.mode = ResponseMode::Plain;
    for (size_t j : order) {
        const Part& p = a.parts[j];
        ParsedTurn turn;
        turn.has_selection = true;
        turn.well_formed = true;
        turn.part_id = p.id;
        const int n = int(rng.integer(1, 3));
        Action total{};
        for (int k = 0; k < 6; ++k) {
            const double gt = k < 3 ? p.final_pose[k] - p.initial_pose[k] : wrap_angle(p.final_pose[k] - p.initial_pose[k]);
            total[k] = gt + (k < 3 ? scale : 0.1 * scale) * rng.normal();
        }
        // Split the total into n actions with random weights (the last one takes the rest).
        Action left = total;
        for (int i = 0; i < n; ++i) {
            const double w = i + 1 == n ? 1.0 : rng.uniform(0.2, 0.8);
            Action act{};
            for (int k = 0; k < 6; ++k) act[k] = w * left[k];
            for (int k = 0; k < 6; ++k) left[k] -= act[k];
            turn.actions.push_back(act);
        }
        r.turns.push_back(std::move(turn));
    }
    return execute_rollout(a, r);
}

}  // namespace cadmate
