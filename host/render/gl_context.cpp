// OSMesa context lifetime: a compatibility-profile context (fixed-function pipeline, which
// Debian 12's llvmpipe OSMesa supports up to GL 4.5 compat) with a 24-bit depth buffer.
#include "render/gl_context.hpp"

#include <GL/osmesa.h>
#include <GL/gl.h>

#include <cstring>
#include <stdexcept>
#include <string>

// Mesa 22's OSMesa keeps a few hundred bytes per context that OSMesaDestroyContext never
// frees (allocated inside OSMesaMakeCurrent). LeakSanitizer reads this hook in sanitizer
// builds (-DCADMATE_SANITIZE=ON) so that leak, which is not ours, does not fail every
// rendering test; elsewhere the function is never called.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace cadmate {

GlContext::GlContext(int width, int height) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    OSMesaContext c = OSMesaCreateContextAttribs(attribs, nullptr);
    // Older OSMesa builds lack the attribute entry point's profile key; the Ext form is the
    // classic API and still gives a compat context.
    if (!c) c = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!c) throw std::runtime_error("OSMesa: cannot create an off-screen OpenGL context");
    ctx_ = c;
    make_current(width, height);
}

GlContext::~GlContext() {
    if (ctx_) OSMesaDestroyContext(static_cast<OSMesaContext>(ctx_));
}

void GlContext::make_current(int width, int height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw std::runtime_error("OSMesa: buffer size " + std::to_string(width) + "x" + std::to_string(height) +
                                 " out of range (1..16384)");
    if (width != width_ || height != height_) {
        buffer_.assign(size_t(width) * size_t(height) * 4, 0);
        width_ = width;
        height_ = height;
    }
    if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(ctx_), buffer_.data(), GL_UNSIGNED_BYTE, width, height))
        throw std::runtime_error("OSMesa: cannot make the context current");
}

std::vector<uint8_t> GlContext::read_rgba() const {
    glFinish();
    // OSMesa's buffer is bottom-up (OSMESA_Y_UP is the default); images are top-down.
    std::vector<uint8_t> out(buffer_.size());
    const size_t row = size_t(width_) * 4;
    for (int y = 0; y < height_; ++y)
        std::memcpy(out.data() + size_t(y) * row, buffer_.data() + size_t(height_ - 1 - y) * row, row);
    return out;
}

const char* GlContext::renderer_string() {
    static std::string s;
    if (s.empty()) {
        const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
        const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        s = std::string(v ? v : "?") + " | " + (r ? r : "?");
    }
    return s.c_str();
}

}  // namespace cadmate
