#include "serve/server.hpp"

#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "serve/bounded_task_queue.hpp"
#include "serve/request_shapes.hpp"
#include "serve/reward_response.hpp"

namespace cadmate::serve {
namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kJson = "application/json";

// cpp-httplib listens with a backlog of 5 (compiled into Debian's library): a trainer's
// burst of connections overflows it and the dropped ones wait a SYN retransmit (1 s) or
// fail. listen() again on the bound socket raises the backlog (Linux keeps the socket).
struct HttpServer : httplib::Server {
    bool widen_backlog() { return svr_sock_ != INVALID_SOCKET && ::listen(svr_sock_, SOMAXCONN) == 0; }
};

std::string dump(const nlohmann::ordered_json& j) {
    return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

// Paths as metric labels: the three routes, everything else "other" (bounded cardinality).
std::string path_label(const std::string& path) {
    return path == "/get_reward" || path == "/health" || path == "/metrics" ? path : "other";
}

}  // namespace

struct RewardServer::Impl {
    const Dataset& dataset;
    const BatchOptions scoring;  // a copy: its sweep function still refers to the caller's cache
    ServeOptions options;
    Metrics metrics;
    std::set<std::string> geometry_seen;  // batcher thread only
    Batcher batcher;
    HttpServer http;
    std::atomic<bool> started{false}, finished{false}, stop_requested{false};

    Impl(const Dataset& d, const BatchOptions& s, ServeOptions o)
        : dataset(d), scoring(s), options(std::move(o)),
          batcher([this](const std::vector<RolloutRecord>& batch) { return score(batch); }, options.batcher) {
        routes();
    }

    std::vector<RolloutResult> score(const std::vector<RolloutRecord>& batch) {
        metrics.batch(batch.size());
        if (scoring.collisions.on)
            for (const RolloutRecord& r : batch) metrics.cache(!geometry_seen.insert(r.assembly).second);
        std::vector<RolloutResult> results = score_batch(dataset, batch, scoring);
        metrics.rollouts(batch.size());
        return results;
    }

    void reply_error(httplib::Response& res, int status, const std::string& kind, const std::string& reason) {
        metrics.error(kind);
        res.status = status;
        res.set_content(dump({{"error", reason}, {"kind", kind}}), kJson);
    }

    void get_reward(const httplib::Request& req, httplib::Response& res) {
        const auto t0 = Clock::now();
        const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.timeout_s));
        metrics.in_flight(1);
        answer(req, res, deadline);
        metrics.in_flight(-1);
        metrics.latency(std::chrono::duration<double>(Clock::now() - t0).count());
    }

    void answer(const httplib::Request& req, httplib::Response& res, Clock::time_point deadline) {
        RequestParse parsed = parse_reward_request(req.body, options.max_items);
        if (!parsed.ok) return reply_error(res, 400, parsed.kind, parsed.reason);
        RewardRequest& request = parsed.request;
        if (std::string why = unknown_assembly_reason(request, dataset); !why.empty())
            return reply_error(res, 400, "unknown_assembly", why);
        std::vector<RolloutResult> results;
        if (!request.records.empty()) {
            std::future<std::vector<RolloutResult>> done;
            switch (batcher.submit(request.records, deadline, done)) {
                case Batcher::Submit::Full:
                    return reply_error(res, 503, "queue_full", "the scoring queue is full (--max-queue); retry later");
                case Batcher::Submit::Stopped:
                    return reply_error(res, 503, "shutting_down", "the server is shutting down");
                case Batcher::Submit::Queued: break;
            }
            metrics.queue_depth(batcher.queued());
            if (done.wait_until(deadline) != std::future_status::ready)
                return reply_error(res, 504, "timeout", "not scored within --timeout (" + std::to_string(options.timeout_s) + " s)");
            try {
                results = done.get();
            } catch (const std::runtime_error& e) {
                return reply_error(res, 504, "timeout", e.what());
            }
            for (const RolloutResult& r : results)
                if (!r.ok) return reply_error(res, 400, "unknown_assembly", r.error);
        }
        request_advantages(request, results, scoring.config);
        res.status = 200;
        res.set_content(dump(reward_response(request, results, scoring.collisions)), kJson);
        metrics.request(path_label(req.path), 200);
    }

    void routes() {
        http.new_task_queue = [this] {
            return new BoundedTaskQueue(size_t(options.http_threads), size_t(options.http_threads));
        };
        http.set_payload_max_length(options.max_body_bytes);
        const auto timeout = std::chrono::duration<double>(options.timeout_s);
        http.set_read_timeout(timeout);
        http.set_write_timeout(timeout);
        http.set_keep_alive_max_count(100000);
        http.set_tcp_nodelay(true);  // small JSON answers: no Nagle delay on keep-alive connections
        http.Post("/get_reward", [this](const httplib::Request& req, httplib::Response& res) { get_reward(req, res); });
        http.Get("/health", [this](const httplib::Request&, httplib::Response& res) {
            nlohmann::ordered_json j = {{"status", "ok"},
                                        {"assemblies", dataset.assemblies.size()},
                                        {"device", options.device},
                                        {"collisions", scoring.collisions.on ? "on" : "off"},
                                        {"queued_rollouts", batcher.queued()}};
            res.set_content(dump(j), kJson);
            metrics.request("/health", 200);
        });
        http.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
            metrics.queue_depth(batcher.queued());
            res.set_content(metrics.prometheus_text(), "text/plain; version=0.0.4");
            metrics.request("/metrics", 200);
        });
        // httplib's own refusals (413 over --max-body-bytes, 404, unparsable HTTP) get a reason too.
        // It runs for every answer >= 400 before it is written, so the request is counted here:
        // counted after writing (httplib's logger), a client could read /metrics before the
        // count of the answer it already has. Answers < 400 are counted by their routes.
        http.set_error_handler(httplib::Server::HandlerWithResponse([this](const httplib::Request& req, httplib::Response& res) {
            metrics.request(path_label(req.path), res.status);
            if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
            if (res.status == 413)
                reply_error(res, 413, "too_large",
                            "request body over --max-body-bytes (" + std::to_string(options.max_body_bytes) + " bytes)");
            else if (res.status == 404)
                reply_error(res, 404, "not_found", "no route " + req.method + " " + req.path.substr(0, 200) +
                                                       " (POST /get_reward, GET /health, GET /metrics)");
            else
                reply_error(res, res.status, "bad_http", "bad HTTP request (status " + std::to_string(res.status) + ")");
            return httplib::Server::HandlerResponse::Handled;
        }));
        http.set_exception_handler([this](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
            std::string what = "unknown error";
            try {
                std::rethrow_exception(ep);
            } catch (const std::exception& e) {
                what = e.what();
            } catch (...) {
            }
            spdlog::error("serve: {}", what);
            reply_error(res, 500, "internal", what);
        });
    }
};

RewardServer::RewardServer(const Dataset& dataset, const BatchOptions& scoring, ServeOptions options)
    : impl_(std::make_unique<Impl>(dataset, scoring, std::move(options))) {}

RewardServer::~RewardServer() {
    stop();
    impl_->batcher.stop();
}

int RewardServer::bind() {
    const ServeOptions& o = impl_->options;
    int port = o.port;
    if (o.port == 0) port = impl_->http.bind_to_any_port(o.host);
    else if (!impl_->http.bind_to_port(o.host, o.port)) port = -1;
    if (port < 0) {
        spdlog::error("serve: cannot bind {}:{}", o.host, o.port);
        return port;
    }
    if (!impl_->http.widen_backlog()) spdlog::warn("serve: could not raise the listen backlog (connection bursts may wait)");
    return port;
}

void RewardServer::serve() {
    impl_->started = true;
    // (seq_cst: either this sees stop_requested, or stop() sees started and waits for us.)
    if (!impl_->stop_requested) impl_->http.listen_after_bind();  // returns after stop(), connections finished
    impl_->batcher.stop();
    impl_->finished = true;
}

void RewardServer::stop() {
    impl_->stop_requested = true;
    if (!impl_->started) return;
    // stop() is a no-op until the listen loop runs: repeat until serve() has returned.
    while (!impl_->finished) {
        impl_->http.stop();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

const Metrics& RewardServer::metrics() const { return impl_->metrics; }

}  // namespace cadmate::serve
