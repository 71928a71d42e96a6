// ffmpeg runs through posix_spawn with an argument vector (no shell, so paths with spaces
// or quotes are safe) and bit-exact flags (no encoder version or timestamps in the file).
#include "render/animation_writer.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "render/png_io.hpp"

extern char** environ;

namespace cadmate {

std::string find_on_path(const std::string& name) {
    const char* path = std::getenv("PATH");
    if (!path) return "";
    std::string p = path;
    size_t start = 0;
    while (start <= p.size()) {
        size_t end = p.find(':', start);
        if (end == std::string::npos) end = p.size();
        const std::string dir = end > start ? p.substr(start, end - start) : ".";
        const std::string full = dir + "/" + name;
        if (::access(full.c_str(), X_OK) == 0 && !std::filesystem::is_directory(full)) return full;
        start = end + 1;
    }
    return "";
}

AnimationWriter::AnimationWriter(std::string dir) : dir_(std::move(dir)) { std::filesystem::create_directories(dir_); }

std::string AnimationWriter::frame_path(size_t i) const { return fmt::format("{}/frame_{:05d}.png", dir_, i); }

void AnimationWriter::add(const Image& frame) { write_png(frame_path(count_++), frame); }

AnimationWriter::Result AnimationWriter::finish(bool try_ffmpeg, const std::string& mp4_path, int fps) {
    Result r{"png", dir_, ""};
    if (!try_ffmpeg || count_ == 0) return r;
    const std::string ffmpeg = find_on_path("ffmpeg");
    if (ffmpeg.empty()) return r;
    const std::vector<std::string> args = {ffmpeg, "-y", "-loglevel", "error", "-framerate", std::to_string(fps),
                                           "-i", dir_ + "/frame_%05d.png",
                                           // yuv420p needs even sizes
                                           "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white", "-c:v", "libx264",
                                           "-pix_fmt", "yuv420p", "-crf", "18", "-fflags", "+bitexact", "-flags:v",
                                           "+bitexact", "-map_metadata", "-1", mp4_path};
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    int status = -1;
    if (posix_spawn(&pid, ffmpeg.c_str(), nullptr, nullptr, argv.data(), environ) != 0 ||
        waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
        !std::filesystem::exists(mp4_path)) {
        r.note = fmt::format("{} failed (status {}); kept the PNG frames", ffmpeg, status);
        return r;
    }
    std::filesystem::remove_all(dir_);
    return {"mp4", mp4_path, ""};
}

}  // namespace cadmate
