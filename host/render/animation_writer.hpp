// Writes an animation: numbered PNG frames in a folder and, when `ffmpeg` is on PATH (and
// allowed), an H.264 MP4 made from them, after which the frames are removed.
#pragma once

#include <string>

#include "render/image.hpp"

namespace cadmate {

// Full path of `name` found on PATH (executable), or "" when absent.
std::string find_on_path(const std::string& name);

class AnimationWriter {
public:
    // Frames go to `dir/frame_%05d.png` (dir is created).
    explicit AnimationWriter(std::string dir);
    void add(const Image& frame);
    size_t frames() const { return count_; }
    std::string frame_path(size_t i) const;

    struct Result {
        std::string format;  // "mp4" or "png"
        std::string path;    // the MP4, or the frame folder
        std::string note;    // why PNG when ffmpeg was tried and failed
    };
    // Encodes `mp4_path` at `fps` when `try_ffmpeg` and ffmpeg is found; PNGs otherwise.
    Result finish(bool try_ffmpeg, const std::string& mp4_path, int fps);

private:
    std::string dir_;
    size_t count_ = 0;
};

}  // namespace cadmate
