// Writes rollouts JSONL around the ground truth of a dataset (data/embedded_default.hpp's
// rollouts_around_gt: exact, noisy, malformed, partial), for end-to-end reward runs on
// machines without Python (the device check's reward stage).
//   rollouts_around_gt DATASET_DIR PER_ASSEMBLY [SEED] > rollouts.jsonl
#include <cstdio>
#include <cstdlib>

#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s DATASET_DIR PER_ASSEMBLY [SEED]\n", argv[0]);
        return 2;
    }
    try {
        cadmate::LoadOptions lo;
        lo.load_meshes = false;  // poses and trajectories are all the text needs
        const cadmate::Dataset d = cadmate::load_dataset(argv[1], lo);
        const uint64_t seed = argc >= 4 ? std::strtoull(argv[3], nullptr, 10) : 1;
        for (const std::string& line : cadmate::rollouts_around_gt(d, size_t(std::atoi(argv[2])), seed))
            std::printf("%s\n", line.c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
