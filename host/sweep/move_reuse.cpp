#include "sweep/move_reuse.hpp"

#include <cstdint>
#include <cstring>
#include <string_view>
#include <unordered_map>

namespace cadmate {

namespace {

template <class T>
void put(std::string& key, const T& v) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &v, sizeof(T));
    key.append(bytes, sizeof(T));
}

}  // namespace

std::string move_sweep_key(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& mv,
                           bool collide_with_all) {
    std::string key = a.id;
    key.push_back('\0');
    // The geometry object too: the cache gives one per assembly id, and the contact names the
    // other part by a.parts[j].id, so the two together fix every part sweep_move reads.
    put(key, reinterpret_cast<uintptr_t>(&g));
    put(key, int32_t(mv.part));
    put(key, mv.start);
    put(key, uint32_t(mv.actions.size()));
    for (const Action& act : mv.actions) put(key, act);
    // The other parts sweep_move checks, each with its pose.
    for (size_t j = 0; j < a.parts.size(); ++j) {
        if (!sweep_checks_part(g, mv, j, collide_with_all)) continue;
        put(key, uint32_t(j));
        put(key, mv.world.at(j));
    }
    return key;
}

std::vector<size_t> first_identical_move(const std::vector<std::string>& keys) {
    std::unordered_map<std::string_view, size_t> first;
    first.reserve(keys.size());
    std::vector<size_t> out(keys.size());
    for (size_t i = 0; i < keys.size(); ++i) out[i] = first.emplace(keys[i], i).first->second;
    return out;
}

DistinctMoves distinct_moves(const std::vector<SweepMoveRef>& refs, bool reuse, bool collide_with_all) {
    DistinctMoves d;
    std::vector<size_t> first(refs.size());
    if (reuse) {
        std::vector<std::string> keys(refs.size());
        for (size_t r = 0; r < refs.size(); ++r)
            keys[r] = move_sweep_key(*refs[r].assembly, *refs[r].geometry, *refs[r].move, collide_with_all);
        first = first_identical_move(keys);
    } else {
        for (size_t r = 0; r < refs.size(); ++r) first[r] = r;
    }
    d.of_ref.resize(refs.size());
    for (size_t r = 0; r < refs.size(); ++r) {
        if (first[r] == r) {
            d.of_ref[r] = d.refs.size();
            d.refs.push_back(refs[r]);
        } else {
            d.of_ref[r] = d.of_ref[first[r]];  // first[r] < r: already placed
        }
    }
    return d;
}

}  // namespace cadmate
