// A progress bar on stderr, drawn only when stderr is a terminal (SPEC 11), thread-safe
// and throttled so workers never wait on it.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <unistd.h>

namespace cadmate::cli {

class ProgressBar {
public:
    ProgressBar(std::string label, size_t total)
        : label_(std::move(label)), total_(total), enabled_(isatty(STDERR_FILENO) && total > 0),
          start_(std::chrono::steady_clock::now()) {}
    ~ProgressBar() { finish(); }

    void update(size_t done) {
        if (!enabled_) return;
        std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
        if (!lock.owns_lock()) return;
        const auto now = std::chrono::steady_clock::now();
        if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
        last_ = now;
        draw(done, now);
    }
    void finish() {
        if (!enabled_ || finished_.exchange(true)) return;
        std::fputc('\n', stderr);
    }

private:
    void draw(size_t done, std::chrono::steady_clock::time_point now) {
        const double frac = double(done) / double(total_);
        const int width = 30, fill = int(frac * width);
        const double secs = std::chrono::duration<double>(now - start_).count();
        std::fprintf(stderr, "\r%s [%.*s%*s] %5.1f%% %zu/%zu %.0f/s", label_.c_str(), fill,
                     "##############################", width - fill, "", 100.0 * frac, done, total_,
                     secs > 0 ? double(done) / secs : 0.0);
        std::fflush(stderr);
    }

    std::string label_;
    size_t total_;
    bool enabled_;
    std::atomic<bool> finished_{false};
    std::mutex mutex_;
    std::chrono::steady_clock::time_point start_, last_{};
};

}  // namespace cadmate::cli
