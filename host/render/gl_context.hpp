// An off-screen OpenGL context (OSMesa: Mesa's software rasteriser, no display, no GPU)
// rendering into a buffer we own. One context per renderer; OSMesa binds a context to the
// calling thread, so a context is used by one thread at a time.
#pragma once

#include <cstdint>
#include <vector>

namespace cadmate {

class GlContext {
public:
    // Throws std::runtime_error when OSMesa cannot create a context.
    GlContext(int width, int height);
    ~GlContext();
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    // Makes the context current on this thread with a width x height RGBA buffer
    // (reallocated when the size changes). Throws on failure.
    void make_current(int width, int height);
    int width() const { return width_; }
    int height() const { return height_; }
    // RGBA8, row 0 = top of the image (OSMesa stores bottom-up; flipped here). Call after
    // drawing; it finishes the GL work first.
    std::vector<uint8_t> read_rgba() const;
    // "4.5 (Compatibility Profile) Mesa 22.3.6 | llvmpipe ..." for logs and docs.
    static const char* renderer_string();

private:
    void* ctx_ = nullptr;  // OSMesaContext (kept opaque so GL headers stay out of this header)
    int width_ = 0, height_ = 0;
    std::vector<uint8_t> buffer_;
};

}  // namespace cadmate
