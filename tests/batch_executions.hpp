// Rollout lines executed into what the batch sweep functions take (their assemblies and
// executions, one each a line that names a known assembly): the tests of the CPU and GPU
// batch sweeps share it.
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "execute/execute.hpp"
#include "parse/rollout_reader.hpp"

namespace cadmate::test {

struct BatchExecutions {
    std::vector<const Assembly*> assemblies;
    std::vector<Execution> executions;
    std::vector<const Execution*> pointers() const {
        std::vector<const Execution*> p;
        for (const Execution& e : executions) p.push_back(&e);
        return p;
    }
};

inline BatchExecutions execute_lines(const Dataset& d, const std::vector<std::string>& lines) {
    BatchExecutions b;
    for (size_t i = 0; i < lines.size(); ++i) {
        const RolloutRecord rec = parse_rollout_line(lines[i], i + 1, "<test>");
        const Assembly* a = d.find(rec.assembly);
        if (!a) continue;
        b.assemblies.push_back(a);
        b.executions.push_back(execute_rollout(*a, parse_record(rec)));
    }
    return b;
}

}  // namespace cadmate::test
