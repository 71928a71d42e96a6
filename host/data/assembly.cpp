#include "data/assembly.hpp"

namespace cadmate {

int Assembly::part_index(const std::string& part_id) const {
    for (size_t i = 0; i < parts.size(); ++i)
        if (parts[i].id == part_id) return static_cast<int>(i);
    return -1;
}

void Dataset::reindex() {
    index.clear();
    for (size_t i = 0; i < assemblies.size(); ++i) index.emplace(assemblies[i].id, i);
}

const Assembly* Dataset::find(const std::string& id) const {
    const auto it = index.find(id);
    return it == index.end() ? nullptr : &assemblies[it->second];
}

}  // namespace cadmate
