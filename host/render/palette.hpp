// Colours: one fixed colour per part id (the same part is the same colour in every image of
// every assembly), the background, edges and the collision red.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace cadmate {

struct Rgb {
    uint8_t r = 0, g = 0, b = 0;
    bool operator==(const Rgb&) const = default;
};

constexpr size_t kPaletteSize = 20;
// The fixed palette (no reds, nothing near white or black: red marks collisions, white is
// the background, near-black the edges).
const std::array<Rgb, kPaletteSize>& part_palette();

// "Part_<n>" -> palette[n mod 20], so the parts of an assembly with up to 20 parts all
// differ; any other id -> palette[FNV-1a(id) mod 20]. A pure function of the id string.
Rgb part_colour(const std::string& part_id);

constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kContactRed{230, 20, 20};
constexpr Rgb kVisibleEdge{25, 25, 25};
constexpr Rgb kHiddenEdge{175, 175, 175};

}  // namespace cadmate
