#include "sweep/flat_moves.hpp"

#include <unordered_map>

namespace cadmate {

FlatMoves flatten_moves(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt) {
    FlatMoves f;
    std::unordered_map<const PartGeometry*, uint32_t> index;
    auto geom_index = [&](const std::shared_ptr<const PartGeometry>& g, const Assembly& a, size_t part) {
        auto [it, fresh] = index.try_emplace(g.get(), uint32_t(f.geoms.size()));
        if (fresh) {
            f.geoms.push_back(g);
            f.geom_keys.push_back(a.id + '\0' + std::to_string(part));
        }
        return it->second;
    };
    f.move_of_ref.assign(refs.size(), -1);
    for (size_t r = 0; r < refs.size(); ++r) {
        const Assembly& a = *refs[r].assembly;
        const AssemblyGeometry& g = *refs[r].geometry;
        const ExecutedMove& mv = *refs[r].move;
        if (mv.part < 0 || size_t(mv.part) >= g.size() || !g[mv.part]) continue;
        hd::MoveDesc m{};
        m.first_other = uint32_t(f.others.size());
        for (size_t j = 0; j < a.parts.size(); ++j)
            if (sweep_checks_part(g, mv, j, opt.collide_with_all))
                f.others.push_back({geom_index(g[j], a, j), uint32_t(j), hd::pose_rigid(mv.world[j].data())});
        m.num_others = uint32_t(f.others.size()) - m.first_other;
        if (m.num_others == 0 || mv.actions.empty()) {
            f.others.resize(m.first_other);
            continue;
        }
        m.moving_geom = geom_index(g[mv.part], a, size_t(mv.part));
        m.radius = g[mv.part]->radius;
        for (int i = 0; i < 6; ++i) m.start[i] = mv.start[i];
        m.first_action = uint32_t(f.actions.size() / 6);
        m.num_actions = uint32_t(mv.actions.size());
        for (const Action& act : mv.actions) f.actions.insert(f.actions.end(), act.begin(), act.end());
        const uint32_t poses = hd::move_pose_count(m, f.actions.data(), opt.step);
        if (poses > kMaxGpuPosesPerMove) {
            f.actions.resize(6 * m.first_action);
            f.others.resize(m.first_other);
            f.move_of_ref[r] = -2;
            continue;
        }
        f.move_of_ref[r] = int64_t(f.moves.size());
        f.moves.push_back(m);
        f.planned_poses += poses;
        f.planned_items += uint64_t(poses) * m.num_others;
    }
    return f;
}

void assign_pose_ranges(FlatMoves& f, const std::vector<uint32_t>& pose_counts) {
    f.item_base.resize(f.moves.size());
    uint64_t poses = 0, items = 0;
    for (size_t m = 0; m < f.moves.size(); ++m) {
        f.moves[m].first_pose = uint32_t(poses);
        f.moves[m].num_poses = pose_counts[m];
        f.item_base[m] = items;
        poses += pose_counts[m];
        items += uint64_t(pose_counts[m]) * f.moves[m].num_others;
    }
    f.total_poses = poses;
    f.total_items = items;
}

std::vector<hd::PoseDesc> integrate_poses_cpu(FlatMoves& f, double step) {
    std::vector<uint32_t> counts(f.moves.size());
    for (size_t m = 0; m < f.moves.size(); ++m) counts[m] = hd::move_pose_count(f.moves[m], f.actions.data(), step);
    assign_pose_ranges(f, counts);
    std::vector<hd::PoseDesc> poses(f.total_poses);
    for (size_t m = 0; m < f.moves.size(); ++m)
        hd::integrate_move(f.moves[m], uint32_t(m), f.actions.data(), step, poses.data());
    return poses;
}

TurnCollision contact_of(const FlatMoves& f, const std::vector<SweepMoveRef>& refs, size_t ref,
                         const hd::PoseDesc& pose, uint32_t other_slot, double depth) {
    const hd::MoveDesc& m = f.moves[size_t(f.move_of_ref[ref])];
    const hd::OtherDesc& o = f.others[m.first_other + other_slot];
    TurnCollision out;
    out.collided = true;
    out.contact = Contact{pose.action, pose.s, refs[ref].assembly->parts[o.part].id, depth};
    return out;
}

}  // namespace cadmate
