#include "data/mesh_parse_util.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace cadmate::detail {

std::string quote_token(std::string_view tok) {
    std::string out = "\"";
    const size_t limit = 40;
    for (size_t i = 0; i < tok.size() && i < limit; ++i) {
        const unsigned char c = static_cast<unsigned char>(tok[i]);
        if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
            out += static_cast<char>(c);
        } else {
            static const char* hex = "0123456789abcdef";
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        }
    }
    if (tok.size() > limit) out += "...";
    return out + "\"";
}

std::string error_message(const DataError& e) {
    const std::string what = e.what();
    const size_t prefix = e.file().size() + 2 + (e.where().empty() ? 0 : e.where().size() + 2);
    return prefix <= what.size() ? what.substr(prefix) : what;
}

std::optional<double> parse_double(std::string_view tok) {
    if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
    if (tok.empty()) return std::nullopt;
    double v = 0.0;
    const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (p != tok.data() + tok.size()) return std::nullopt;
    if (ec == std::errc::result_out_of_range) {
        // from_chars refuses both overflow and underflow; underflow (1e-320) is a fine
        // number, overflow (1e999) becomes an infinity the caller rejects as non-finite.
        const std::string copy(tok);
        return std::strtod(copy.c_str(), nullptr);
    }
    if (ec != std::errc()) return std::nullopt;
    return v;
}

std::optional<float> parse_float(std::string_view tok) {
    if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
    if (tok.empty()) return std::nullopt;
    float v = 0.0f;
    const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (p != tok.data() + tok.size()) return std::nullopt;
    if (ec == std::errc::result_out_of_range) {
        const std::string copy(tok);
        return std::strtof(copy.c_str(), nullptr);
    }
    if (ec != std::errc()) return std::nullopt;
    return v;
}

std::optional<int64_t> parse_int(std::string_view tok) {
    if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
    if (tok.empty()) return std::nullopt;
    int64_t v = 0;
    const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (ec != std::errc() || p != tok.data() + tok.size()) return std::nullopt;
    return v;
}

bool MeshBuilder::finite3(float x, float y, float z) { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }

void MeshBuilder::bad_vertex(double x, double y, double z, const std::string& where) const {
    // Coordinates are stored as float (core/mesh.hpp): a double beyond float range is as
    // unusable as an infinity.
    throw DataError(file_, where,
                    "vertex coordinate is not a finite float (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                        std::to_string(z) + ")");
}

void MeshBuilder::add_triangle(uint32_t a, uint32_t b, uint32_t c) {
    if (a == b || b == c || a == c) {
        ++degenerate_;
        return;
    }
    mesh_.triangles.push_back({a, b, c});
}

void MeshBuilder::add_polygon(const uint32_t* idx, size_t n) {
    if (n < 3) {
        ++degenerate_;
        return;
    }
    for (size_t k = 1; k + 1 < n; ++k) add_triangle(idx[0], idx[k], idx[k + 1]);
}

Mesh MeshBuilder::finish(MeshLoadInfo* info) {
    if (mesh_.triangles.empty()) {
        throw DataError(file_, "",
                        degenerate_ ? "no triangles left: all " + std::to_string(degenerate_) +
                                          " are degenerate (repeated vertex index)"
                                    : std::string("no triangles"));
    }
    if (info) info->degenerate_dropped += degenerate_;
    return std::move(mesh_);
}

bool TextTokens::next(std::string_view& tok) {
    while (pos_ < s_.size()) {
        const char c = s_[pos_];
        if (c == '\n') {
            ++next_line_;
        } else if (c == '\r') {
            // "\r\n" counts once; a lone '\r' (old Mac) is a line end too
            if (pos_ + 1 >= s_.size() || s_[pos_ + 1] != '\n') ++next_line_;
        } else if (c != ' ' && c != '\t' && c != '\v' && c != '\f') {
            break;
        }
        ++pos_;
    }
    if (pos_ >= s_.size()) return false;
    const size_t start = pos_;
    while (pos_ < s_.size()) {
        const char c = s_[pos_];
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') break;
        ++pos_;
    }
    line_ = next_line_;
    tok = s_.substr(start, pos_ - start);
    return true;
}

void TextTokens::skip_line() {
    while (pos_ < s_.size() && s_[pos_] != '\n' && s_[pos_] != '\r') ++pos_;
}

float load_f32_le(const unsigned char* p) {
    return std::bit_cast<float>(load_u32_le(p));
}

}  // namespace cadmate::detail
