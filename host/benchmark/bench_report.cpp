#include "benchmark/bench_report.hpp"

#include <thread>

namespace cadmate::bench {

nlohmann::ordered_json bench_json(const BenchOptions& o, const BenchInputs& in, const DeviceChoice& device,
                                  const MachineInfo& m, const WorkloadResult& r) {
    nlohmann::ordered_json j;
    j["format"] = "cadmate-bench/1";
    j["workload"] = o.workload;
    j["version"] = m.version;
    j["commit"] = m.commit;
    j["machine"] = {{"cpu", m.cpu}, {"cores", m.cores}};
    j["threads"] = o.threads > 0 ? unsigned(o.threads) : m.cores;
    j["device"] = {{"requested", o.device}, {"ran", device_name(device.device)}, {"detail", device.detail}};
    j["config"] = {{"rollouts", o.rollouts},
                   {"assemblies", o.assemblies},
                   {"parts", {o.min_parts, o.max_parts}},
                   {"part_triangles", o.part_triangles},
                   {"eps", o.eps},
                   {"step", o.sweep_step()},
                   {"points", o.points},
                   {"seed", o.seed},
                   {"warmup", o.warmup},
                   {"repeats", o.repeats},
                   {"dataset", in.dataset_path.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(in.dataset_path)}};
    j["inputs"] = {{"assemblies", in.dataset.assemblies.size()},
                   {"rollouts", in.records.size()},
                   {"parts", in.parts},
                   {"triangles", in.triangles},
                   {"mean_triangles_per_part", in.parts ? double(in.triangles) / double(in.parts) : 0.0}};
    const double med = r.timing.median_s();
    j["timing"] = {{"unit", r.unit},
                   {"items", r.items},
                   {"median_s", med},
                   {"min_s", r.timing.min_s()},
                   {"max_s", r.timing.max_s()},
                   {"runs_s", r.timing.runs_s},
                   {"per_second", med > 0 ? double(r.items) / med : 0.0},
                   {"ms_per_item", r.items ? 1e3 * med / double(r.items) : 0.0}};
    j["work"] = r.work;
    j["check"] = r.check;
    if (!r.split.is_null()) j["split"] = r.split;
    return j;
}

void print_bench_table(std::FILE* out, const nlohmann::ordered_json& j) {
    const auto& t = j["timing"];
    const auto& in = j["inputs"];
    std::fprintf(out, "cadmate bench %s | %s, %u cores, %u threads | device %s | %s (%s)\n",
                 j["workload"].get<std::string>().c_str(), j["machine"]["cpu"].get<std::string>().c_str(),
                 j["machine"]["cores"].get<unsigned>(), j["threads"].get<unsigned>(),
                 j["device"]["detail"].get<std::string>().c_str(), j["version"].get<std::string>().c_str(),
                 j["commit"].get<std::string>().c_str());
    std::fprintf(out, "  inputs   %zu assemblies, %zu rollouts, %zu parts, %.0f triangles/part\n",
                 in["assemblies"].get<size_t>(), in["rollouts"].get<size_t>(), in["parts"].get<size_t>(),
                 in["mean_triangles_per_part"].get<double>());
    std::fprintf(out, "  %-10s %10s %12s %12s %12s %14s %12s\n", "unit", "items", "median s", "min s", "max s",
                 "items/s", "ms/item");
    std::fprintf(out, "  %-10s %10zu %12.4f %12.4f %12.4f %14.1f %12.4f   (median of %zu, %d warm-up)\n",
                 t["unit"].get<std::string>().c_str(), t["items"].get<size_t>(), t["median_s"].get<double>(),
                 t["min_s"].get<double>(), t["max_s"].get<double>(), t["per_second"].get<double>(),
                 t["ms_per_item"].get<double>(), t["runs_s"].size(), j["config"]["warmup"].get<int>());
    for (const auto& [k, v] : j["work"].items()) std::fprintf(out, "  work  %-18s %s\n", k.c_str(), v.dump().c_str());
    for (const auto& [k, v] : j["check"].items()) {
        std::string s = v.dump();
        if (s.size() > 100) s = s.substr(0, 97) + "...";
        std::fprintf(out, "  check %-18s %s\n", k.c_str(), s.c_str());
    }
    if (j.contains("split"))
        for (const auto& [k, v] : j["split"].items())
            std::fprintf(out, "  split %-18s %.4f s\n", k.c_str(), v.get<double>());
}

}  // namespace cadmate::bench
