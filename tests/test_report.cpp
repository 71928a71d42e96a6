// `cadmate report` (issue 7): rewards lines become rows (first contact, bad lines kept),
// the HTML has one sortable row per rollout, escapes model text and needs no network; the
// binary end to end on a small synthetic dataset, and bad input.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>

#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "mesh_builders.hpp"
#include "test_assemblies.hpp"
#include "render/png_io.hpp"
#include "report/html_report.hpp"
#include "report/report_rows.hpp"
#include "synth/synth.hpp"

namespace fs = std::filesystem;
using namespace cadmate;
using nlohmann::json;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

size_t count(const std::string& hay, const std::string& needle) {
    size_t n = 0;
    for (size_t at = hay.find(needle); at != std::string::npos; at = hay.find(needle, at + 1)) ++n;
    return n;
}

json scored_line(double reward, bool passed) {
    return {{"assembly", "a1"},
            {"group", "g"},
            {"rollout", 3},
            {"line", 7},
            {"mode", "plain"},
            {"reward", reward},
            {"spatial", 0.5},
            {"collision_free", 0.25},
            {"format", 1.0},
            {"advantage", -0.1},
            {"passed", passed},
            {"errors", json::array()},
            {"parts",
             {{{"id", "Part_2"}, {"collided", false}},
              {{"id", "Part_3"},
               {"collided", true},
               {"contact", {{"action", 1}, {"s", 0.4}, {"with", "Part_1"}, {"depth", 0.031}}}}}},
            {"collisions", "on"}};
}

}  // namespace

TEST(ReportRows, ScoredLineKeepsComponentsAndFirstContact) {
    const ReportRow r = parse_rewards_line(scored_line(0.625, true).dump(), 4);
    EXPECT_TRUE(r.scored);
    EXPECT_EQ(r.line, 4u);
    EXPECT_EQ(r.rollout_line, 7u);
    EXPECT_EQ(r.assembly, "a1");
    EXPECT_EQ(r.rollout, 3);
    EXPECT_DOUBLE_EQ(r.reward, 0.625);
    EXPECT_DOUBLE_EQ(r.spatial, 0.5);
    EXPECT_DOUBLE_EQ(r.collision_free, 0.25);
    EXPECT_DOUBLE_EQ(r.format, 1.0);
    EXPECT_DOUBLE_EQ(r.advantage, -0.1);
    EXPECT_TRUE(r.passed);
    // The contact's action index is 0-based in the JSONL, shown 1-based.
    EXPECT_EQ(r.first_contact, "Part_3 hit Part_1 (action 2, s 0.40, depth 0.031)");
    EXPECT_TRUE(r.errors.empty());
}

TEST(ReportRows, BadLinesBecomeRowsWithTheReason) {
    const ReportRow bad = parse_rewards_line(R"({"assembly":"ghost","reward":null,"error":"line 3: unknown assembly ghost"})", 3);
    EXPECT_FALSE(bad.scored);
    ASSERT_EQ(bad.errors.size(), 1u);
    EXPECT_EQ(bad.errors[0], "line 3: unknown assembly ghost");
    const ReportRow junk = parse_rewards_line("{not json", 9);
    EXPECT_FALSE(junk.scored);
    ASSERT_EQ(junk.errors.size(), 1u);
    EXPECT_NE(junk.errors[0].find("line 9"), std::string::npos);
    json partial = scored_line(0.5, false);
    partial.erase("spatial");
    const ReportRow p = parse_rewards_line(partial.dump(), 2);
    EXPECT_TRUE(p.scored);
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_NE(p.errors[0].find("spatial"), std::string::npos);
    EXPECT_THROW(read_rewards_rows("/nonexistent/rewards.jsonl"), std::runtime_error);
}

TEST(ReportHtml, EveryRowOnceSortableEscapedAndOffline) {
    ReportPage page;
    const std::vector<double> rewards = {0.25, 0.875, 0.5, 0.125, 1.0};
    for (size_t i = 0; i < rewards.size(); ++i) {
        ReportRow r = parse_rewards_line(scored_line(rewards[i], rewards[i] > 0.6).dump(), i + 1);
        r.images = {"img/a1/line" + std::to_string(i) + "_v045.png"};
        page.rows.push_back(r);
    }
    ReportRow bad = parse_rewards_line(R"({"assembly":"<b>x</b>","reward":null,"error":"Select <|Part_1|> & 'more'"})", 6);
    page.rows.push_back(bad);
    const std::string h = render_html(page);
    EXPECT_EQ(count(h, "<tr class=\"row "), rewards.size() + 1);
    // Each reward cell carries its value as the sort key, and the header is clickable.
    for (double r : rewards) EXPECT_NE(h.find(fmt::format("class=\"num reward\" data-v=\"{:.17g}\"", r)), std::string::npos) << r;
    EXPECT_NE(h.find("data-v=\"-1e300\""), std::string::npos);  // the unscored row sorts last
    EXPECT_NE(h.find("<th class=\"sort\" data-type=\"num\" id=\"reward\">reward</th>"), std::string::npos);
    EXPECT_NE(h.find("addEventListener('click'"), std::string::npos);
    // Model text and ids are escaped; nothing is fetched from the network.
    EXPECT_EQ(h.find("<b>x</b>"), std::string::npos);
    EXPECT_NE(h.find("&lt;b&gt;x&lt;/b&gt;"), std::string::npos);
    EXPECT_NE(h.find("Select &lt;|Part_1|&gt; &amp; &#39;more&#39;"), std::string::npos);
    EXPECT_EQ(h.find("http://"), std::string::npos);
    EXPECT_EQ(h.find("https://"), std::string::npos);
    EXPECT_EQ(h.find("<script src"), std::string::npos);
    EXPECT_EQ(h.find("<link"), std::string::npos);
    EXPECT_EQ(count(h, "<img "), rewards.size());
    // A contact image is shown with its own label.
    page.rows[0].contact_image = "img/a1/line1_contact.png";
    EXPECT_NE(render_html(page).find("src=\"img/a1/line1_contact.png\" alt=\"first contact\""), std::string::npos);
    // Summary over the scored rows: mean of the five rewards, two of five pass.
    EXPECT_NE(h.find("6 rollouts, 5 scored, mean reward 0.5500, pass rate 40.0%"), std::string::npos);
}

namespace {

int run_cli(const std::string& args, std::string* err = nullptr) {
    const fs::path e = fs::temp_directory_path() / ("cadmate-report-cli-" + std::to_string(::getpid()) + ".err");
    const int st = std::system((std::string(CADMATE_CLI_PATH) + " " + args + " >/dev/null 2>" + e.string()).c_str());
    if (err) *err = slurp(e);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace

TEST(ReportCli, SyntheticRolloutsEndToEnd) {
    const fs::path dir = fs::temp_directory_path() / ("cadmate-report-e2e-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    SynthOptions so;
    so.seed = 3;
    so.min_parts = so.max_parts = 3;
    so.segments = 8;
    const Assembly a = synth_assembly(so, 0);
    write_dataset((dir / "ds").string(), {a});
    Dataset ds;
    ds.assemblies = {a};
    ds.reindex();
    const auto lines = rollouts_around_gt(ds, 8, 1);
    {
        std::ofstream f(dir / "r.jsonl");
        for (const auto& l : lines) f << l << "\n";
        f << json{{"assembly", "ghost"}, {"text", ""}}.dump() << "\n";  // a bad line: unknown assembly
    }
    const std::string d = (dir / "ds").string(), r = (dir / "r.jsonl").string(), rw = (dir / "rw.jsonl").string();
    ASSERT_EQ(run_cli("reward --dataset " + d + " --rollouts " + r + " --out " + rw), 0);
    std::string err;
    ASSERT_EQ(run_cli("report --dataset " + d + " --rewards " + rw + " --rollouts " + r + " --size 32 --out " +
                          (dir / "rep").string(),
                      &err),
              0)
        << err;
    const std::string h = slurp(dir / "rep" / "index.html");
    EXPECT_EQ(count(h, "<tr class=\"row "), lines.size() + 1);
    for (size_t i = 1; i <= lines.size() + 1; ++i) EXPECT_NE(h.find("data-line=\"" + std::to_string(i) + "\""), std::string::npos) << i;
    EXPECT_NE(h.find("unknown assembly ghost"), std::string::npos);
    // Every image the page shows exists: per scored row the reference and three final views.
    const std::regex src("src=\"([^\"]+)\"");
    size_t images = 0;
    for (auto it = std::sregex_iterator(h.begin(), h.end(), src); it != std::sregex_iterator(); ++it, ++images)
        EXPECT_TRUE(fs::exists(dir / "rep" / (*it)[1].str())) << (*it)[1].str();
    EXPECT_EQ(images, lines.size() * 4);
    // Missing rewards file: a clear error naming it.
    EXPECT_EQ(run_cli("report --dataset " + d + " --rewards " + (dir / "nope.jsonl").string() + " --out " +
                          (dir / "rep2").string(),
                      &err),
              1);
    EXPECT_NE(err.find("nope.jsonl"), std::string::npos) << err;
    EXPECT_EQ(run_cli("report --dataset " + d + " --out " + (dir / "rep3").string()), 2);  // --rewards missing
    fs::remove_all(dir);
}

TEST(ReportCli, CollidedRolloutGetsItsContactImage) {
    const fs::path dir = fs::temp_directory_path() / ("cadmate-report-hit-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    // A peg that should come down onto a slab; one rollout stops on it, one goes 1 unit into it.
    const Assembly a = test_assemblies::peg_on_slab("peg");
    write_dataset((dir / "ds").string(), {a});
    auto text = [](const char* dz) {
        return std::string("<trajectory>Select <|Part_1|> to assemble, <|begin_of_action|>[0, 0, ") + dz +
               ", 0, 0, 0]<|end_of_action|></trajectory>";
    };
    {
        std::ofstream f(dir / "r.jsonl");
        f << json{{"assembly", "peg"}, {"mode", "plain"}, {"text", text("-4")}}.dump() << "\n";
        f << json{{"assembly", "peg"}, {"mode", "plain"}, {"text", text("-5")}}.dump() << "\n";
    }
    const std::string d = (dir / "ds").string(), r = (dir / "r.jsonl").string(), rw = (dir / "rw.jsonl").string();
    ASSERT_EQ(run_cli("reward --collisions on --dataset " + d + " --rollouts " + r + " --out " + rw), 0);
    std::string err;
    ASSERT_EQ(run_cli("report --dataset " + d + " --rewards " + rw + " --rollouts " + r + " --size 64 --out " +
                          (dir / "rep").string(),
                      &err),
              0)
        << err;
    const std::string h = slurp(dir / "rep" / "index.html");
    EXPECT_EQ(count(h, ".png\" alt=\"first contact\""), 1u);
    EXPECT_NE(h.find("src=\"img/peg/line00002_contact.png\""), std::string::npos);
    EXPECT_NE(h.find("Part_1 hit Part_0 (action 1"), std::string::npos);
    const Image contact = read_png((dir / "rep" / "img" / "peg" / "line00002_contact.png").string());
    size_t red = 0;
    for (int y = 0; y < contact.height; ++y)
        for (int x = 0; x < contact.width; ++x) {
            const Rgb c = contact.at(x, y);
            red += c.r > 80 && c.r > 2.5 * c.g && c.r > 2.5 * c.b;
        }
    EXPECT_GT(red, 3u);
    EXPECT_FALSE(fs::exists(dir / "rep" / "img" / "peg" / "line00001_contact.png"));
    fs::remove_all(dir);
}
