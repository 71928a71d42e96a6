// A small, portable RNG: xoshiro256** seeded through splitmix64. Used wherever results
// must be identical on every machine and standard library (synthetic data, embedded
// default rollouts, surface sampling) - std::*_distribution differs across libraries.
#pragma once

#include <cmath>
#include <cstdint>

namespace cadmate {

inline uint64_t splitmix64(uint64_t& state) {
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

class Rng {
public:
    explicit Rng(uint64_t seed) {
        uint64_t s = seed;
        for (auto& w : s_) w = splitmix64(s);
    }
    // Stream `stream` of `seed`: independent generators for (seed, index) pairs.
    Rng(uint64_t seed, uint64_t stream) : Rng(seed ^ (0xd1b54a32d192ed03ULL * (stream + 1))) {}

    uint64_t next() {
        const uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    // Uniform in [0, 1) with 53 random bits.
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    // Uniform integer in [lo, hi] (inclusive); rejection keeps it unbiased.
    int64_t integer(int64_t lo, int64_t hi) {
        const uint64_t span = uint64_t(hi - lo) + 1;
        if (span == 0) return int64_t(next());
        const uint64_t limit = UINT64_MAX - UINT64_MAX % span;
        uint64_t x;
        do x = next(); while (x >= limit);
        return lo + int64_t(x % span);
    }
    // Standard normal by Box-Muller (one value per call; portable, no cached state).
    double normal() {
        const double u1 = 1.0 - uniform();  // (0, 1]
        const double u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }

private:
    static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    uint64_t s_[4];
};

}  // namespace cadmate
