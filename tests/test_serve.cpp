// `cadmate serve` end to end on loopback (issue 9): both request shapes give the numbers
// `cadmate reward` writes for the same rollouts (identical JSON values), empty in -> empty
// out, bad requests -> 400/413 with a reason, /health, /metrics counters.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "data/embedded_default.hpp"
#include "serve_test_util.hpp"
#include "sweep/sweep_rollout.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using cadmate::test::LiveServer;
using cadmate::test::post_reward;

namespace {


// A synthetic dataset on disk, rollouts around its GT (every kind: exact, noisy, malformed,
// missing parts, cot and plain) and what `cadmate reward` answers for them.
struct Inputs {
    fs::path dir;
    cadmate::Dataset dataset;
    std::vector<json> rollouts;  // the JSONL lines
    std::vector<json> expected;  // `cadmate reward` output, line for line
};

Inputs make_inputs(const std::string& name, const std::string& synth_args, const std::string& reward_args) {
    Inputs in;
    in.dir = fs::temp_directory_path() / ("cadmate-serve-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(in.dir);
    fs::create_directories(in.dir);
    const std::string ds = (in.dir / "ds").string();
    EXPECT_EQ(cadmate::test::run_cli("synth --out " + ds + " " + synth_args, "cadmate-serve-test").status, 0);
    cadmate::LoadOptions lo;
    in.dataset = cadmate::load_dataset(ds, lo);
    std::ofstream f(in.dir / "r.jsonl");
    for (const std::string& l : cadmate::rollouts_around_gt(in.dataset, 8, 99)) {
        in.rollouts.push_back(json::parse(l));
        f << l << "\n";
    }
    f.close();
    const auto r = cadmate::test::run_cli(
        "reward --dataset " + ds + " --rollouts " + (in.dir / "r.jsonl").string() + " " + reward_args, "cadmate-serve-test");
    EXPECT_EQ(r.status, 0);
    in.expected = cadmate::test::json_lines(r.out);
    EXPECT_EQ(in.expected.size(), in.rollouts.size());
    return in;
}

const Inputs& inputs() {
    static const Inputs in = make_inputs("off", "--count 3 --parts 2-4 --seed 11", "");
    return in;
}

// The extended body for rollout lines: responses as given (text or turns), explicit groups.
json extended_body(const std::vector<json>& rollouts) {
    json b = {{"responses", json::array()}, {"assemblies", json::array()}, {"modes", json::array()}, {"groups", json::array()}};
    for (const json& r : rollouts) {
        b["responses"].push_back(r.contains("turns") ? r["turns"] : r["text"]);
        b["assemblies"].push_back(r["assembly"]);
        b["modes"].push_back(r["mode"]);
        b["groups"].push_back(r["group"]);
    }
    return b;
}

const std::string kPrompt =
    "<|im_start|>system\nYou assemble parts.<|im_end|>\n<|im_start|>user\nAssemble the parts.<|im_end|>\n"
    "<|im_start|>assistant\n";

// The OpenRLHF body for rollout lines, as its trainer decodes them: prompt + response +
// end-of-turn + padding; cot turns interleaved with user turns (the state images).
json openrlhf_body(const std::vector<json>& rollouts) {
    json b = {{"query", json::array()}, {"prompts", json::array()}, {"labels", json::array()}};
    for (size_t i = 0; i < rollouts.size(); ++i) {
        const json& r = rollouts[i];
        std::string response;
        if (r.contains("turns")) {
            for (size_t t = 0; t < r["turns"].size(); ++t) {
                if (t) response += "\n<|im_start|>user\nCurrent state: <image><|im_end|>\n<|im_start|>assistant\n";
                response += r["turns"][t].get<std::string>() + "<|im_end|>";
            }
        } else {
            response = r["text"].get<std::string>() + "<|im_end|>";
        }
        b["query"].push_back(kPrompt + response + "\n<|endoftext|><|endoftext|>");
        b["prompts"].push_back(kPrompt);
        const std::string mode = r["mode"];
        // Alternate the two label forms; cot needs the JSON form to say its mode.
        if (mode == "plain" && i % 2 == 0) b["labels"].push_back(r["assembly"]);
        else b["labels"].push_back(json{{"assembly", r["assembly"]}, {"mode", mode}}.dump());
    }
    return b;
}

cadmate::serve::ServeOptions small_limits() {
    cadmate::serve::ServeOptions o;
    o.max_body_bytes = 1 << 20;
    o.max_items = 500;
    o.http_threads = 8;
    o.batcher.window = std::chrono::microseconds(2000);
    return o;
}

// The value of one sample line of the Prometheus text (0 when absent).
double metric(const std::string& text, const std::string& sample) {
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l))
        if (l.size() > sample.size() && l.compare(0, sample.size(), sample) == 0 && l[sample.size()] == ' ')
            return std::stod(l.substr(sample.size() + 1));
    return 0;
}

}  // namespace

TEST(Serve, ExtendedShapeMatchesCadmateRewardLineForLine) {
    const Inputs& in = inputs();
    ASSERT_FALSE(in.expected.empty());
    LiveServer srv(in.dataset, cadmate::BatchOptions{}, small_limits());
    ASSERT_GT(srv.port, 0);
    auto c = srv.client();
    const auto r = post_reward(c, extended_body(in.rollouts).dump());
    ASSERT_EQ(r.status, 200) << r.body;
    const json j = r.json();
    ASSERT_EQ(j["details"].size(), in.expected.size());
    ASSERT_EQ(j["advantages"].size(), in.expected.size());
    for (size_t i = 0; i < in.expected.size(); ++i) {
        const json& e = in.expected[i];
        EXPECT_EQ(j["details"][i], e) << "item " << i;  // every field, the per-part details included
        EXPECT_EQ(j["rewards"][i], e["reward"]);
        EXPECT_EQ(j["scores"][i], e["reward"]);
        EXPECT_EQ(j["advantages"][i], e["advantage"]);
        EXPECT_EQ(j["extra_logs"]["spatial"][i], e["spatial"]);
        EXPECT_EQ(j["extra_logs"]["collision_free"][i], e["collision_free"]);
        EXPECT_EQ(j["extra_logs"]["format"][i], e["format"]);
        EXPECT_EQ(j["extra_logs"]["passed"][i].get<double>(), e["passed"].get<bool>() ? 1.0 : 0.0);
    }
    // Without groups: no advantages key (the details still carry the default-group ones).
    json b = extended_body(in.rollouts);
    b.erase("groups");
    const json k = post_reward(c, b.dump()).json();
    EXPECT_FALSE(k.contains("advantages"));
    EXPECT_EQ(k["rewards"], j["rewards"]);
}

TEST(Serve, OpenRLHFShapeMatchesCadmateReward) {
    const Inputs& in = inputs();
    LiveServer srv(in.dataset, cadmate::BatchOptions{}, small_limits());
    auto c = srv.client();
    const auto r = post_reward(c, openrlhf_body(in.rollouts).dump());
    ASSERT_EQ(r.status, 200) << r.body;
    const json j = r.json();
    ASSERT_EQ(j["rewards"].size(), in.expected.size());
    EXPECT_FALSE(j.contains("details"));
    size_t perfect = 0;
    for (size_t i = 0; i < in.expected.size(); ++i) {
        const json& e = in.expected[i];
        EXPECT_EQ(j["rewards"][i], e["reward"]) << "item " << i << ": " << in.rollouts[i].dump().substr(0, 200);
        EXPECT_EQ(j["scores"][i], e["reward"]);
        EXPECT_EQ(j["extra_logs"]["spatial"][i], e["spatial"]);
        EXPECT_EQ(j["extra_logs"]["collision_free"][i], e["collision_free"]);
        EXPECT_EQ(j["extra_logs"]["format"][i], e["format"]);
        EXPECT_EQ(j["extra_logs"]["passed"][i].get<double>(), e["passed"].get<bool>() ? 1.0 : 0.0);
        perfect += e["reward"] == 1.0;
    }
    EXPECT_GE(perfect, 2 * in.dataset.assemblies.size());  // the GT in both modes: the chat markers were cut off
}

TEST(Serve, ConcurrentSingleSampleRequestsAreBatchedAndExact) {
    // verl/OpenRLHF send one sample a request: many at once, each gets its own answer.
    const Inputs& in = inputs();
    cadmate::serve::ServeOptions o = small_limits();
    o.http_threads = 16;
    LiveServer srv(in.dataset, cadmate::BatchOptions{}, o);
    std::vector<std::thread> clients;
    std::atomic<size_t> wrong{0}, answered{0};
    for (size_t t = 0; t < 8; ++t)
        clients.emplace_back([&, t] {
            auto c = srv.client();
            for (size_t i = t; i < in.rollouts.size(); i += 8) {
                const json j = post_reward(c, extended_body({in.rollouts[i]}).dump()).json();
                if (j.is_discarded() || !j.contains("rewards") || j["rewards"].size() != 1 ||
                    j["rewards"][0] != in.expected[i]["reward"] || j["details"][0]["parts"] != in.expected[i]["parts"])
                    ++wrong;
                ++answered;
            }
        });
    for (auto& t : clients) t.join();
    EXPECT_EQ(answered.load(), in.rollouts.size());
    EXPECT_EQ(wrong.load(), 0u);
    const std::string m = srv.server.metrics().prometheus_text();
    EXPECT_EQ(metric(m, "cadmate_serve_rollouts_total"), double(in.rollouts.size()));
    EXPECT_EQ(metric(m, "cadmate_serve_batch_size_count"), metric(m, "cadmate_serve_batches_total"));
    EXPECT_EQ(metric(m, "cadmate_serve_batch_size_sum"), double(in.rollouts.size()));
}

TEST(Serve, EmptyListsInEmptyListsOut) {
    LiveServer srv(inputs().dataset, cadmate::BatchOptions{}, small_limits());
    auto c = srv.client();
    const json empty_logs = {{"spatial", json::array()}, {"collision_free", json::array()}, {"format", json::array()},
                             {"passed", json::array()}};
    auto r = post_reward(c, R"({"query": [], "prompts": [], "labels": []})");
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_EQ(r.json(), (json{{"rewards", json::array()}, {"scores", json::array()}, {"extra_logs", empty_logs}}));
    r = post_reward(c, R"({"responses": [], "assemblies": [], "groups": []})");
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_EQ(r.json(), (json{{"rewards", json::array()},
                              {"scores", json::array()},
                              {"extra_logs", empty_logs},
                              {"advantages", json::array()},
                              {"details", json::array()}}));
}

TEST(Serve, BadRequestsGet400WithAReasonAndTheServerGoesOn) {
    const Inputs& in = inputs();
    // A 64 KiB body limit, so the oversized body below (100 KB) fits the loopback socket
    // buffers: the server answers 413 without reading it all, and a body larger than the
    // buffers could make the client's write fail first (a flaky connection reset, not a 413).
    cadmate::serve::ServeOptions limits = small_limits();
    limits.max_body_bytes = 64 << 10;
    LiveServer srv(in.dataset, cadmate::BatchOptions{}, limits);
    auto c = srv.client();
    const std::string id = in.dataset.assemblies.front().id;
    struct Case {
        std::string body, kind, says;
    };
    const std::vector<Case> cases = {
        {"{\"query\": [\"x\"", "malformed_json", "malformed JSON"},
        {"\xff\xfe garbage", "malformed_json", "malformed JSON"},
        {"[1, 2]", "bad_shape", "expected a JSON object"},
        {"{}", "bad_shape", "OpenRLHF"},
        {R"({"query": ["a"], "prompts": [""], "labels": ["ghost"]})", "unknown_assembly", "unknown assembly ghost"},
        {R"({"responses": ["a", "b"], "assemblies": [")" + id + R"(", "ghost2"]})", "unknown_assembly",
         "item 1: unknown assembly ghost2"},
        {R"({"query": ["a", "b"], "labels": ["x"]})", "bad_shape", "labels: has 1 items, expected 2"},
        {R"({"responses": [3], "assemblies": [")" + id + R"("]})", "bad_shape", "responses[0]"},
        {R"({"responses": ["a"], "assemblies": [")" + id + R"("], "modes": ["fast"]})", "bad_shape", "modes[0]"},
        {R"({"query": ["a"], "labels": ["{\"mode\": \"cot\"}"]})", "bad_shape", "labels[0].assembly: missing"},
    };
    for (const Case& k : cases) {
        const auto r = post_reward(c, k.body);
        EXPECT_EQ(r.status, 400) << k.body;
        const json j = r.json();
        ASSERT_TRUE(j.is_object()) << r.body;
        EXPECT_EQ(j["kind"], k.kind) << k.body;
        EXPECT_NE(j["error"].get<std::string>().find(k.says), std::string::npos) << j["error"] << " for " << k.body;
    }
    // Over the item limit (500) and the body limit (64 KiB).
    json many = {{"responses", json::array()}, {"assemblies", json::array()}};
    for (int i = 0; i < 501; ++i) {
        many["responses"].push_back("");
        many["assemblies"].push_back(id);
    }
    auto r = post_reward(c, many.dump());
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(r.json()["kind"], "too_many_items");
    r = post_reward(c, R"({"responses": [")" + std::string(100000, 'x') + R"("], "assemblies": [")" + id + "\"]}");
    EXPECT_EQ(r.status, 413);
    EXPECT_EQ(r.json()["kind"], "too_large");
    // Still serving, with the right answer.
    r = post_reward(c, extended_body({in.rollouts[0]}).dump());
    ASSERT_EQ(r.status, 200);
    EXPECT_EQ(r.json()["rewards"][0], in.expected[0]["reward"]);
    const std::string m = srv.server.metrics().prometheus_text();
    EXPECT_EQ(metric(m, "cadmate_serve_errors_total{kind=\"malformed_json\"}"), 2.0);
    EXPECT_EQ(metric(m, "cadmate_serve_errors_total{kind=\"unknown_assembly\"}"), 2.0);
    EXPECT_EQ(metric(m, "cadmate_serve_errors_total{kind=\"bad_shape\"}"), 6.0);
    EXPECT_EQ(metric(m, "cadmate_serve_errors_total{kind=\"too_many_items\"}"), 1.0);
    EXPECT_EQ(metric(m, "cadmate_serve_errors_total{kind=\"too_large\"}"), 1.0);
    EXPECT_EQ(metric(m, "cadmate_serve_requests_total{path=\"/get_reward\",code=\"400\"}"), double(cases.size() + 1));
    EXPECT_EQ(metric(m, "cadmate_serve_requests_total{path=\"/get_reward\",code=\"200\"}"), 1.0);
    EXPECT_EQ(metric(m, "cadmate_serve_rollouts_total"), 1.0);
}

TEST(Serve, HealthMetricsAndUnknownRoutes) {
    const Inputs& in = inputs();
    LiveServer srv(in.dataset, cadmate::BatchOptions{}, small_limits());
    auto c = srv.client();
    auto h = c.Get("/health");
    ASSERT_TRUE(h);
    EXPECT_EQ(h->status, 200);
    const json hj = json::parse(h->body);
    EXPECT_EQ(hj["status"], "ok");
    EXPECT_EQ(hj["assemblies"], in.dataset.assemblies.size());
    EXPECT_EQ(hj["collisions"], "off");

    auto m0 = c.Get("/metrics");
    ASSERT_TRUE(m0);
    EXPECT_EQ(m0->status, 200);
    EXPECT_NE(m0->get_header_value("Content-Type").find("text/plain"), std::string::npos);
    EXPECT_NE(m0->body.find("# TYPE cadmate_serve_request_duration_seconds histogram"), std::string::npos);
    EXPECT_EQ(metric(m0->body, "cadmate_serve_rollouts_total"), 0.0);

    std::vector<json> three(in.rollouts.begin(), in.rollouts.begin() + 3);
    ASSERT_EQ(post_reward(c, extended_body(three).dump()).status, 200);
    ASSERT_EQ(post_reward(c, "nope").status, 400);
    auto nf = c.Get("/nothing-here");
    ASSERT_TRUE(nf);
    EXPECT_EQ(nf->status, 404);
    EXPECT_EQ(json::parse(nf->body)["kind"], "not_found");

    auto m1 = c.Get("/metrics");
    ASSERT_TRUE(m1);
    const std::string& t = m1->body;
    EXPECT_EQ(metric(t, "cadmate_serve_rollouts_total"), 3.0);
    EXPECT_EQ(metric(t, "cadmate_serve_batches_total"), 1.0);
    EXPECT_EQ(metric(t, "cadmate_serve_batch_size_bucket{le=\"2\"}"), 0.0);  // one batch of 3 rollouts
    EXPECT_EQ(metric(t, "cadmate_serve_batch_size_bucket{le=\"4\"}"), 1.0);
    EXPECT_EQ(metric(t, "cadmate_serve_request_duration_seconds_count"), 2.0);  // the two /get_reward
    EXPECT_EQ(metric(t, "cadmate_serve_requests_total{path=\"/health\",code=\"200\"}"), 1.0);
    EXPECT_EQ(metric(t, "cadmate_serve_requests_total{path=\"/metrics\",code=\"200\"}"), 1.0);
    EXPECT_EQ(metric(t, "cadmate_serve_requests_total{path=\"other\",code=\"404\"}"), 1.0);
    EXPECT_EQ(metric(t, "cadmate_serve_errors_total{kind=\"malformed_json\"}"), 1.0);
    EXPECT_EQ(metric(t, "cadmate_serve_geometry_cache_hits_total"), 0.0);  // collisions off: no geometry
}

TEST(Serve, CollisionsOnMatchCadmateRewardAndCountCacheHits) {
    // One small assembly (coarse meshes) so the sweeps stay fast; same flags both sides.
    static const Inputs in = make_inputs("on", "--count 1 --parts 2-3 --seed 3 --segments 8", "--collisions on --threads 1");
    ASSERT_FALSE(in.expected.empty());
    cadmate::LoadOptions lo;
    lo.load_meshes = true;
    const cadmate::Dataset ds = cadmate::load_dataset((in.dir / "ds").string(), lo);
    cadmate::GeometryCache cache;
    cadmate::BatchOptions opt;
    opt.collisions.on = true;
    opt.threads = 1;
    cadmate::SweepOptions so;
    opt.sweep = cadmate::make_sweep_function(cache, so, nullptr);
    LiveServer srv(ds, opt, small_limits());
    auto c = srv.client();
    const auto r = post_reward(c, extended_body(in.rollouts).dump());
    ASSERT_EQ(r.status, 200) << r.body;
    const json j = r.json();
    ASSERT_EQ(j["details"].size(), in.expected.size());
    for (size_t i = 0; i < in.expected.size(); ++i) {
        EXPECT_EQ(j["details"][i], in.expected[i]) << "item " << i;
        EXPECT_EQ(j["details"][i]["collisions"], "on");
    }
    const std::string m = srv.server.metrics().prometheus_text();
    EXPECT_EQ(metric(m, "cadmate_serve_geometry_cache_misses_total"), 1.0);  // one assembly
    EXPECT_EQ(metric(m, "cadmate_serve_geometry_cache_hits_total"), double(in.rollouts.size() - 1));
}

TEST(Serve, StopFinishesInFlightRequests) {
    const Inputs& in = inputs();
    cadmate::serve::ServeOptions o = small_limits();
    o.batcher.window = std::chrono::microseconds(300000);  // requests sit in the batcher when stop() comes
    auto srv = std::make_unique<LiveServer>(in.dataset, cadmate::BatchOptions{}, o);
    std::vector<std::thread> clients;
    std::vector<int> status(4, -1);
    std::atomic<int> answered{0};
    for (int t = 0; t < 4; ++t)
        clients.emplace_back([&, t] {
            auto c = srv->client();
            status[t] = post_reward(c, extended_body({in.rollouts[t]}).dump()).status;
            ++answered;
        });
    // Stop once every request is inside the server (received, waiting for its batch).
    while (answered == 0 && metric(srv->server.metrics().prometheus_text(), "cadmate_serve_in_flight_requests") < 4.0)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    srv.reset();  // stop(): graceful
    for (auto& t : clients) t.join();
    for (int t = 0; t < 4; ++t) EXPECT_EQ(status[t], 200) << "request " << t;
}
