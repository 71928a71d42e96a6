// The `cadmate` binary end to end: exit statuses of SPEC 11, the bad-line rules of SPEC 9,
// the embedded default, synth -> reward -> filter on disk.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "device/device_select.hpp"
#include "data/embedded_default.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using cadmate::test::CliRun;
CliRun run_cli(const std::string& args) { return cadmate::test::run_cli(args); }


fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("cadmate-cli-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

}  // namespace

TEST(Cli, UsageErrorsExitTwo) {
    EXPECT_EQ(run_cli("").status, 2);
    EXPECT_EQ(run_cli("no-such-command").status, 2);
    EXPECT_EQ(run_cli("reward --eps -1").status, 2);
    EXPECT_EQ(run_cli("reward --dataset /tmp").status, 2);  // --rollouts missing
    EXPECT_EQ(run_cli("synth").status, 2);                  // --out required
    EXPECT_EQ(run_cli("reward --help").status, 0);
}

TEST(Cli, EmbeddedDefaultShowsEveryField) {
    const CliRun r = run_cli("reward");
    ASSERT_EQ(r.status, 0);
    const auto out = cadmate::test::json_lines(r.out);
    const auto expected = cadmate::make_embedded_default();
    ASSERT_EQ(out.size(), expected.lines.size());
    size_t passed = 0, failed = 0, errors = 0, bad = 0, perfect = 0;
    for (const auto& j : out) {
        EXPECT_EQ(j.at("collisions"), "off");
        if (j.at("reward").is_null()) {
            ++bad;
            continue;
        }
        if (j.at("passed").get<bool>()) ++passed; else ++failed;
        if (!j.at("errors").empty()) ++errors;
        if (j.at("reward").get<double>() == 1.0) ++perfect;
        EXPECT_TRUE(j.contains("advantage"));
        EXPECT_FALSE(j.at("parts").empty());
    }
    EXPECT_GT(passed, 0u);
    EXPECT_GT(failed, 0u);
    EXPECT_GT(errors, 0u);
    EXPECT_EQ(bad, 2u);  // an unknown assembly and a truncated JSON line
    EXPECT_GE(perfect, 2 * expected.dataset.assemblies.size());  // GT in both modes
}

TEST(Cli, SynthRewardFilterOnDisk) {
    const fs::path dir = temp_dir("e2e");
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 3 --parts 3-5 --seed 5").status, 0);
    const cadmate::Dataset ds = cadmate::load_dataset((dir / "ds").string());
    ASSERT_EQ(ds.assemblies.size(), 3u);
    ASSERT_TRUE(ds.failed.empty());

    // Per assembly: 3 GT rollouts and 1 empty one -> pass@k keeps every group (3 of 4 pass).
    std::ofstream f(dir / "r.jsonl");
    size_t n = 0;
    for (const auto& a : ds.assemblies) {
        for (int k = 0; k < 3; ++k, ++n)
            f << json{{"assembly", a.id}, {"mode", "plain"}, {"text", cadmate::gt_plain_text(a)}}.dump() << "\n";
        f << json{{"assembly", a.id}, {"mode", "plain"}, {"text", "nothing"}}.dump() << "\n";
        ++n;
    }
    f << "{broken\n";
    f << json{{"assembly", "ghost"}, {"text", ""}}.dump() << "\n";
    f.close();

    const std::string base = "reward --dataset " + (dir / "ds").string() + " --rollouts " + (dir / "r.jsonl").string();
    CliRun r = run_cli(base);
    ASSERT_EQ(r.status, 0);
    auto out = cadmate::test::json_lines(r.out);
    ASSERT_EQ(out.size(), n + 2);
    EXPECT_TRUE(out[n]["reward"].is_null());
    EXPECT_NE(out[n]["error"].get<std::string>().find("line " + std::to_string(n + 1)), std::string::npos);
    EXPECT_NE(out[n + 1]["error"].get<std::string>().find("unknown assembly ghost"), std::string::npos);
    EXPECT_EQ(out[0]["reward"].get<double>(), 1.0);
    EXPECT_TRUE(out[0]["passed"].get<bool>());
    EXPECT_FALSE(out[3]["passed"].get<bool>());
    // Advantages within a group: three equal GT rewards above one bad one.
    EXPECT_GT(out[0]["advantage"].get<double>(), 0.0);
    EXPECT_LT(out[3]["advantage"].get<double>(), 0.0);

    EXPECT_EQ(run_cli(base + " --strict").status, 1);
    ASSERT_EQ(run_cli(base + " --out " + (dir / "rw.jsonl").string()).status, 0);
    r = run_cli("filter --rewards " + (dir / "rw.jsonl").string());
    ASSERT_EQ(r.status, 0);
    out = cadmate::test::json_lines(r.out);
    ASSERT_EQ(out.size(), 3u);
    EXPECT_EQ(out[0]["k"], 4);
    EXPECT_EQ(out[0]["passed"], 3);
    fs::remove_all(dir);
}

TEST(Cli, CollisionsOnSaysSoAndKeepsGroundTruthClear) {
    const fs::path dir = temp_dir("coll");
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 1 --parts 2-3 --seed 3 --segments 8").status, 0);
    const cadmate::Dataset ds = cadmate::load_dataset((dir / "ds").string());
    ASSERT_EQ(ds.assemblies.size(), 1u);
    const auto& a = ds.assemblies[0];
    std::ofstream f(dir / "r.jsonl");
    f << json{{"assembly", a.id}, {"mode", "plain"}, {"text", cadmate::gt_plain_text(a)}}.dump() << "\n";
    f.close();
    const CliRun r = run_cli("reward --collisions on --eps 0.01 --dataset " + (dir / "ds").string() + " --rollouts " +
                             (dir / "r.jsonl").string());
    ASSERT_EQ(r.status, 0);
    const auto out = cadmate::test::json_lines(r.out);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0]["collisions"], "on");
    EXPECT_DOUBLE_EQ(out[0]["eps"].get<double>(), 0.01);
    EXPECT_DOUBLE_EQ(out[0]["step"].get<double>(), 0.01);  // default step = eps
    EXPECT_DOUBLE_EQ(out[0]["collision_free"].get<double>(), 1.0);
    for (const auto& p : out[0]["parts"]) EXPECT_FALSE(p["collided"].get<bool>());
    fs::remove_all(dir);
}

// `reward --device auto` sweeps on the GPU where there is one (else the CPU) and scores
// every line as `--device cpu` does, byte for byte. "Gpu" in the name: the device machine's
// GPU stage runs it (with the bundle's binary, CADMATE_CLI), where auto has a GPU to take.
TEST(ScoringDeviceGpu, AutoTakesTheGpuWhereThereIsOneWithTheCpusLines) {
    const fs::path dir = temp_dir("auto");
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 2 --parts 3-4 --seed 5 --segments 8").status, 0);
    const cadmate::Dataset ds = cadmate::load_dataset((dir / "ds").string());
    std::ofstream f(dir / "r.jsonl");
    for (const auto& a : ds.assemblies)
        f << json{{"assembly", a.id}, {"mode", "plain"}, {"text", cadmate::gt_plain_text(a)}}.dump() << "\n";
    f.close();
    const std::string common =
        "reward --collisions on --dataset " + (dir / "ds").string() + " --rollouts " + (dir / "r.jsonl").string();
    const auto stderr_of = [&](const std::string& log) {
        std::ifstream in(fs::temp_directory_path() / (log + "-" + std::to_string(::getpid()) + ".err"));
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    const CliRun on_auto = cadmate::test::run_cli("--log-level info " + common + " --device auto", "cadmate-auto-device");
    const CliRun on_cpu = cadmate::test::run_cli(common + " --device cpu", "cadmate-cpu-device");
    ASSERT_EQ(on_auto.status, 0);
    ASSERT_EQ(on_cpu.status, 0);
    EXPECT_EQ(on_auto.out, on_cpu.out);
    const std::string said = stderr_of("cadmate-auto-device");
    if (cadmate::cuda_gpus() > 0)
        EXPECT_NE(said.find("collision sweeps on the GPU"), std::string::npos) << said;
    else
        EXPECT_NE(said.find("device: cpu (auto requested)"), std::string::npos) << said;
    fs::remove_all(dir);
}
