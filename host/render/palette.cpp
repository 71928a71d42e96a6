// Palette: Tableau-20 without its two reds, plus two extra hues, reordered so neighbouring
// part numbers get contrasting colours (dark/light and hue alternate).
#include "render/palette.hpp"

#include "parse/action_parser.hpp"

namespace cadmate {

const std::array<Rgb, kPaletteSize>& part_palette() {
    static const std::array<Rgb, kPaletteSize> p = {{
        {31, 119, 180},   // blue
        {255, 127, 14},   // orange
        {44, 160, 44},    // green
        {148, 103, 189},  // purple
        {23, 190, 207},   // cyan
        {188, 189, 34},   // olive
        {140, 86, 75},    // brown
        {227, 119, 194},  // pink
        {127, 127, 127},  // grey
        {174, 199, 232},  // light blue
        {255, 187, 120},  // light orange
        {152, 223, 138},  // light green
        {197, 176, 213},  // light purple
        {158, 218, 229},  // light cyan
        {219, 219, 141},  // light olive
        {196, 156, 148},  // light brown
        {247, 182, 210},  // light pink
        {0, 109, 111},    // teal
        {230, 171, 2},    // gold
        {102, 102, 170},  // slate
    }};
    return p;
}

Rgb part_colour(const std::string& id) {
    const long n = part_number(id);
    if (n >= 0) return part_palette()[size_t(n) % kPaletteSize];
    uint64_t h = 1469598103934665603ull;  // FNV-1a 64: stable across platforms and runs
    for (unsigned char ch : id) {
        h ^= ch;
        h *= 1099511628211ull;
    }
    return part_palette()[h % kPaletteSize];
}

}  // namespace cadmate
