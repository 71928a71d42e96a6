// Throughput of the action-language parser (MB/s, single thread) on a deterministic ~64 MB
// mix of model outputs: valid plain responses (Fig. 13), valid cot turns (Fig. 14),
// corrupted versions of both (bad numbers, wrong arity, missing or nested tags, truncation,
// spliced random bytes) and pure garbage, cut into responses of 0.3-4 KB. Each benchmark
// runs enough passes over its responses to process >= 1 GiB.
//
//   build-<you>/bench_parser [--benchmark_filter=Mixed]
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "parse/action_parser.hpp"

namespace {

using cadmate::ParsedResponse;
using cadmate::ParsedTurn;

enum class Mode { CotTurn, CotText, Plain };
enum class Kind { ValidPlain, ValidCot, Corrupt, Garbage };

struct Response {
    Mode mode;
    Kind kind;
    std::string text;
};

// splitmix64: a fixed generator, so the corpus is the same on every machine and library
// (std distributions are implementation-defined).
struct Rng {
    uint64_t s;
    uint64_t next() {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    size_t below(size_t n) { return static_cast<size_t>(next() % n); }
    double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

const char* const kWords[] = {"part", "cylindrical", "rod", "plate", "hole", "aligned", "with", "the",
                              "sub-assembly", "bracket", "units", "length", "width", "height", "flush",
                              "inserted", "through", "bore", "exposed", "surface", "pin", "slot", "<|Part_4|>",
                              "3.32", "fits", "and", "its", "role", "is", "a", "spacer"};

std::string words(Rng& rng, size_t bytes) {
    std::string out;
    while (out.size() < bytes) {
        out += kWords[rng.below(sizeof kWords / sizeof *kWords)];
        out += rng.below(12) == 0 ? ". " : " ";
    }
    return out;
}

std::string number(Rng& rng) {
    char buf[40];
    const double x = (rng.unit() * 2 - 1) * (rng.below(4) == 0 ? 3.1416 : 12.0);
    switch (rng.below(4)) {
        case 0: std::snprintf(buf, sizeof buf, "%.17g", x); break;
        case 1: std::snprintf(buf, sizeof buf, "%.1f", x); break;
        case 2: std::snprintf(buf, sizeof buf, "0.00"); break;
        default: std::snprintf(buf, sizeof buf, "%.2f", x); break;
    }
    return buf;
}

std::string selection(Rng& rng) {
    std::string s = "Select <|Part_" + std::to_string(rng.below(16)) + "|> to assemble, <|begin_of_action|>";
    const size_t n = 1 + rng.below(3);
    for (size_t a = 0; a < n; ++a) {
        s += a ? ", [" : "[";
        for (int k = 0; k < 6; ++k) s += (k ? ", " : "") + number(rng);
        s += "]";
    }
    return s + "<|end_of_action|>";
}

std::string plain_response(Rng& rng, size_t target) {
    std::string s;
    while (s.size() < target) s += "<trajectory>" + selection(rng) + "</trajectory>\n";
    return s;
}

std::string cot_turn(Rng& rng, size_t target) {
    const size_t text = target > 400 ? target - 300 : 100;
    return "<description> " + words(rng, text * 6 / 10) + "</description>\n<constraint> " + words(rng, text * 4 / 10) +
           "</constraint>\n " + selection(rng);
}

// One defect of the kinds a sampled model produces.
void corrupt(Rng& rng, std::string& s) {
    const size_t at = rng.below(s.size());
    switch (rng.below(7)) {
        case 0: {  // a bad or out-of-range number
            static const char* const bad[] = {"nan", "1e999", "-", "0x1f", "10000.5", "1.2.3", "inf"};
            const size_t p = s.find_first_of("0123456789", at);
            if (p != std::string::npos) s.replace(p, 1, bad[rng.below(7)]);
            break;
        }
        case 1: {  // five numbers in an action
            const size_t p = s.find(", ", s.find('[', at) == std::string::npos ? 0 : s.find('[', at));
            if (p != std::string::npos) s.erase(p, s.find_first_of(",]", p + 2) - p);
            break;
        }
        case 2: {  // a tag dropped
            static const char* const tags[] = {"</description>", "<constraint>", "<|end_of_action|>",
                                               "</trajectory>", "<|begin_of_action|>", "to assemble,"};
            const std::string tag = tags[rng.below(6)];
            const size_t p = s.find(tag, at);
            if (p != std::string::npos) s.erase(p, tag.size());
            break;
        }
        case 3: s.insert(at, rng.below(2) ? "<trajectory>" : "<description>"); break;  // nested tag
        case 4: s.resize(at); break;                                                    // truncated
        case 5: {                                                                       // random bytes
            std::string junk(1 + rng.below(64), '\0');
            for (auto& c : junk) c = static_cast<char>(rng.next());
            s.insert(at, junk);
            break;
        }
        default: s.insert(at, " Let me think about this step by step. "); break;  // chatter
    }
}

std::vector<Response> make_corpus(size_t total_bytes) {
    Rng rng{20240611};
    std::vector<Response> out;
    size_t bytes = 0;
    while (bytes < total_bytes) {
        const size_t target = 300 + rng.below(4096 - 300);
        Response r;
        const size_t pick = rng.below(10);
        if (pick < 3) {
            r = {Mode::Plain, Kind::ValidPlain, plain_response(rng, target)};
        } else if (pick < 6) {
            r = {rng.below(4) ? Mode::CotTurn : Mode::CotText, Kind::ValidCot, cot_turn(rng, target)};
        } else if (pick < 9) {
            const bool plain = rng.below(2);
            r = {plain ? Mode::Plain : Mode::CotTurn, Kind::Corrupt,
                 plain ? plain_response(rng, target) : cot_turn(rng, target)};
            for (size_t k = 1 + rng.below(3); k > 0 && !r.text.empty(); --k) corrupt(rng, r.text);
        } else {
            r = {static_cast<Mode>(rng.below(3)), Kind::Garbage, std::string(target, '\0')};
            for (auto& c : r.text) c = static_cast<char>(rng.next());
        }
        if (r.text.size() > 4096) r.text.resize(4096);
        bytes += r.text.size();
        out.push_back(std::move(r));
    }
    return out;
}

size_t parse_one(const Response& r) {
    switch (r.mode) {
        case Mode::CotTurn: {
            const ParsedTurn t = cadmate::parse_cot_turn(r.text);
            benchmark::DoNotOptimize(t.actions.data());
            return t.has_selection;
        }
        case Mode::CotText: {
            const ParsedResponse p = cadmate::parse_cot_text(r.text);
            benchmark::DoNotOptimize(p.turns.data());
            return p.turns.size();
        }
        default: {
            const ParsedResponse p = cadmate::parse_plain(r.text);
            benchmark::DoNotOptimize(p.turns.data());
            return p.turns.size();
        }
    }
}

void run(benchmark::State& state, const std::vector<const Response*>& set, size_t set_bytes) {
    size_t sink = 0;
    for (auto _ : state)
        for (const Response* r : set) sink += parse_one(*r);
    benchmark::DoNotOptimize(sink);
    state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * set_bytes));
    state.counters["responses"] = static_cast<double>(set.size());
    state.counters["set_MB"] = static_cast<double>(set_bytes) / 1e6;
}

}  // namespace

int main(int argc, char** argv) {
    static const std::vector<Response> corpus = make_corpus(64u << 20);
    struct Set {
        const char* name;
        int kind;  // -1: all
    };
    static std::vector<std::vector<const Response*>> sets;
    static std::vector<size_t> set_bytes;
    const Set defs[] = {{"BM_ParseMixed", -1},
                        {"BM_ParseValidPlain", static_cast<int>(Kind::ValidPlain)},
                        {"BM_ParseValidCot", static_cast<int>(Kind::ValidCot)},
                        {"BM_ParseCorrupt", static_cast<int>(Kind::Corrupt)},
                        {"BM_ParseGarbage", static_cast<int>(Kind::Garbage)}};
    sets.resize(std::size(defs));
    set_bytes.resize(std::size(defs));
    for (size_t i = 0; i < std::size(defs); ++i) {
        for (const Response& r : corpus)
            if (defs[i].kind < 0 || static_cast<int>(r.kind) == defs[i].kind) {
                sets[i].push_back(&r);
                set_bytes[i] += r.text.size();
            }
        constexpr size_t kGiB = size_t{1} << 30;
        const size_t passes = (kGiB + set_bytes[i] - 1) / set_bytes[i];
        benchmark::RegisterBenchmark(defs[i].name, [i](benchmark::State& st) { run(st, sets[i], set_bytes[i]); })
            ->Iterations(static_cast<benchmark::IterationCount>(passes))
            ->Unit(benchmark::kMillisecond);
    }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
