// `cadmate eval` end to end (issue 4 scope 3-4): exit statuses, the JSON report's shape,
// GT rollouts scoring CD 0 / PA 100%, --pick, bad lines, the poses JSONL, and the
// --points-out clouds re-checked by brute force against the report's numbers.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using cadmate::test::CliRun;
CliRun run_cli(const std::string& args) { return cadmate::test::run_cli(args, "cadmate-eval-cli"); }

fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("cadmate-eval-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

json read_json(const fs::path& p) {
    std::ifstream f(p);
    return json::parse(f);
}

// A vertex-only PLY as written by --points-out (binary little endian float x y z).
std::vector<std::array<double, 3>> read_ply_points(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::string line;
    size_t n = 0;
    bool le = false;
    while (std::getline(f, line) && line != "end_header") {
        if (line.rfind("element vertex ", 0) == 0) n = std::stoul(line.substr(15));
        if (line == "format binary_little_endian 1.0") le = true;
    }
    EXPECT_TRUE(le) << p;
    std::vector<std::array<double, 3>> out(n);
    for (auto& q : out)
        for (double& c : q) {
            unsigned char b[4];
            f.read(reinterpret_cast<char*>(b), 4);
            const uint32_t u = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
            float v;
            std::memcpy(&v, &u, 4);
            c = v;
        }
    EXPECT_TRUE(bool(f)) << p;
    return out;
}

double brute_chamfer(const std::vector<std::array<double, 3>>& a, const std::vector<std::array<double, 3>>& b) {
    auto directed = [](const auto& x, const auto& y) {
        double sum = 0;
        for (const auto& p : x) {
            double best = std::numeric_limits<double>::infinity();
            for (const auto& q : y)
                best = std::min(best, (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                          (p[2] - q[2]) * (p[2] - q[2]));
            sum += best;
        }
        return sum / double(x.size());
    };
    return directed(a, b) + directed(b, a);
}

// A small synthetic dataset written by the CLI itself.
struct Fixture {
    fs::path dir;
    cadmate::Dataset ds;
    std::string ds_arg;
};
Fixture make_fixture(const std::string& name, const std::string& synth_args) {
    Fixture f;
    f.dir = temp_dir(name);
    f.ds_arg = (f.dir / "ds").string();
    EXPECT_EQ(run_cli("synth --out " + f.ds_arg + " " + synth_args).status, 0);
    f.ds = cadmate::load_dataset(f.ds_arg);
    return f;
}

}  // namespace

TEST(EvalCli, UsageErrorsExitTwo) {
    EXPECT_EQ(run_cli("eval").status, 2);                                      // --dataset required
    EXPECT_EQ(run_cli("eval --dataset /tmp").status, 2);                       // neither input
    EXPECT_EQ(run_cli("eval --dataset /tmp --rollouts a --poses b").status, 2);  // both
    EXPECT_EQ(run_cli("eval --dataset /tmp --rollouts a --pick worst").status, 2);
    EXPECT_EQ(run_cli("eval --dataset /nonexistent --rollouts a").status, 1);  // runtime failure
}

TEST(EvalCli, GroundTruthRolloutsReportShapeAndPick) {
    Fixture fx = make_fixture("gt", "--count 4 --parts 2-8 --seed 9 --segments 8");
    ASSERT_EQ(fx.ds.assemblies.size(), 4u);
    // Per assembly: an empty response (every part left at its initial pose), then the GT.
    std::ofstream f(fx.dir / "r.jsonl");
    for (const auto& a : fx.ds.assemblies) {
        f << json{{"assembly", a.id}, {"mode", "plain"}, {"text", "nothing"}}.dump() << "\n";
        f << json{{"assembly", a.id}, {"mode", "plain"}, {"text", cadmate::gt_plain_text(a)}}.dump() << "\n";
    }
    f << "{broken\n";                                                // line 9
    f << json{{"assembly", "ghost"}, {"text", ""}}.dump() << "\n";  // line 10
    f.close();
    const std::string base = "eval --dataset " + fx.ds_arg + " --rollouts " + (fx.dir / "r.jsonl").string() +
                             " --points 256 --threads 2";

    // best: the GT line of each assembly, CD ~0 and PA 100%.
    CliRun r = run_cli(base + " --pick best --out " + (fx.dir / "best.json").string());
    ASSERT_EQ(r.status, 0);
    EXPECT_NE(r.out.find("2-5 parts"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("11-15 parts"), std::string::npos);
    const json best = read_json(fx.dir / "best.json");
    for (const char* key : {"all", "2-5", "6-10", "11-15"}) {
        ASSERT_TRUE(best["summary"].contains(key)) << key;
        for (const char* stat : {"n", "mmd", "cd_mean", "cd_median", "pa"}) EXPECT_TRUE(best["summary"][key].contains(stat));
    }
    EXPECT_EQ(best["summary"]["all"]["n"], 4);
    EXPECT_EQ(best["summary"]["11-15"]["n"], 0);
    EXPECT_TRUE(best["summary"]["11-15"]["cd_mean"].is_null());
    EXPECT_EQ(best["summary"]["2-5"]["n"].get<int>() + best["summary"]["6-10"]["n"].get<int>(), 4);
    EXPECT_EQ(best["summary"]["all"]["pa"].get<double>(), 1.0);
    EXPECT_LT(best["summary"]["all"]["cd_mean"].get<double>(), 1e-12);
    EXPECT_LT(best["summary"]["all"]["mmd"].get<double>(), 1e-12);
    ASSERT_EQ(best["assemblies"].size(), 4u);
    for (size_t i = 0; i < 4; ++i) {
        const json& row = best["assemblies"][i];
        const auto& a = fx.ds.assemblies[i];
        EXPECT_EQ(row["id"], a.id);
        EXPECT_EQ(row["parts"], a.parts.size());
        EXPECT_EQ(row["line"], 2 * i + 2);
        EXPECT_EQ(row["candidates"], 2);
        EXPECT_EQ(row["pa"].get<double>(), 1.0);
        EXPECT_LT(row["cd"].get<double>(), 1e-12);
        ASSERT_EQ(row["part_cd"].size(), a.parts.size());
        for (const auto& p : a.parts) EXPECT_LT(row["part_cd"][p.id].get<double>(), 1e-12);
    }
    ASSERT_EQ(best["bad_lines"].size(), 2u);
    EXPECT_EQ(best["bad_lines"][0]["line"], 9);
    EXPECT_EQ(best["bad_lines"][1]["error"], "line 10: unknown assembly ghost");

    // first: the empty responses, parts far from home.
    r = run_cli(base + " --out " + (fx.dir / "first.json").string());
    ASSERT_EQ(r.status, 0);
    const json first = read_json(fx.dir / "first.json");
    EXPECT_EQ(first["pick"], "first");
    for (const auto& row : first["assemblies"]) {
        EXPECT_EQ(row["line"].get<int>() % 2, 1);
        EXPECT_GT(row["cd"].get<double>(), 0.0);
        EXPECT_LT(row["pa"].get<double>(), 1.0);  // only the base is where it belongs
        EXPECT_LE(row["mmd_cd"].get<double>(), row["cd"].get<double>());
    }
    EXPECT_EQ(run_cli(base + " --strict").status, 1);  // two bad lines
}

TEST(EvalCli, PosesJsonlAndPointsOutRecheck) {
    Fixture fx = make_fixture("poses", "--count 2 --parts 3-4 --seed 12 --segments 8");
    ASSERT_EQ(fx.ds.assemblies.size(), 2u);
    const auto& a0 = fx.ds.assemblies[0];
    const auto& a1 = fx.ds.assemblies[1];
    std::ofstream f(fx.dir / "p.jsonl");
    json j0 = {{"assembly", a0.id}, {"poses", json::object()}};
    for (const auto& p : a0.parts) {
        auto pose = p.final_pose;
        if (p.id != a0.base) pose[0] += 0.4, pose[5] += 0.3;  // every movable part off
        j0["poses"][p.id] = pose;
    }
    json j1 = {{"assembly", a1.id}, {"poses", json::object()}};
    for (const auto& p : a1.parts) j1["poses"][p.id] = p.final_pose;
    f << j0.dump() << "\n" << j1.dump() << "\n";
    f << json{{"assembly", a1.id}, {"poses", {{a1.parts[0].id, {1, 2, 3}}}}}.dump() << "\n";
    f.close();
    const fs::path pts = fx.dir / "clouds";
    const CliRun r = run_cli("eval --dataset " + fx.ds_arg + " --poses " + (fx.dir / "p.jsonl").string() +
                             " --points 300 --seed 4 --out " + (fx.dir / "e.json").string() + " --points-out " + pts.string());
    ASSERT_EQ(r.status, 0);
    const json e = read_json(fx.dir / "e.json");
    EXPECT_EQ(e["input_kind"], "poses");
    ASSERT_EQ(e["assemblies"].size(), 2u);
    EXPECT_EQ(e["assemblies"][1]["cd"].get<double>(), 0.0);  // exact final poses: the same points
    EXPECT_EQ(e["assemblies"][1]["pa"].get<double>(), 1.0);
    ASSERT_EQ(e["bad_lines"].size(), 1u);
    EXPECT_NE(e["bad_lines"][0]["error"].get<std::string>().find("line 3: poses." + a1.parts[0].id + ": expected 6 numbers, got 3"),
              std::string::npos);

    // The written clouds are the ones measured: brute-force CD on them gives the report's.
    const json& row = e["assemblies"][0];
    double moved = 0;
    for (const auto& p : a0.parts) {
        const auto pred = read_ply_points(pts / a0.id / (p.id + ".pred.ply"));
        const auto gt = read_ply_points(pts / a0.id / (p.id + ".gt.ply"));
        ASSERT_EQ(pred.size(), 300u);
        ASSERT_EQ(gt.size(), 300u);
        const double ref = brute_chamfer(pred, gt);
        const double cd = row["part_cd"][p.id].get<double>();
        EXPECT_NEAR(cd, ref, 1e-6 * ref) << p.id;
        if (p.id == a0.base) EXPECT_EQ(cd, 0.0);
        else moved += cd > 0;
        for (const auto& q : gt)  // normalised by the GT box: inside [-0.5, 0.5]^3
            for (double c : q) EXPECT_LE(std::fabs(c), 0.5 + 1e-6);
    }
    EXPECT_EQ(moved, double(a0.parts.size() - 1));
    EXPECT_TRUE(fs::exists(pts / a1.id / (a1.parts[0].id + ".gt.ply")));

    // Another run, on one thread: the same report.
    ASSERT_EQ(run_cli("eval --dataset " + fx.ds_arg + " --poses " + (fx.dir / "p.jsonl").string() +
                      " --points 300 --seed 4 --threads 1 --out " + (fx.dir / "e1.json").string())
                  .status,
              0);
    EXPECT_EQ(read_json(fx.dir / "e1.json"), e);
    fs::remove_all(fx.dir);
}
