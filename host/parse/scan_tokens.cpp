#include "parse/scan_tokens.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

#include "parse/scan_util.hpp"

namespace cadmate::parse_detail {

std::string_view tag_text(Tag t) {
    switch (t) {
        case Tag::Desc: return "<description>";
        case Tag::DescEnd: return "</description>";
        case Tag::Cons: return "<constraint>";
        case Tag::ConsEnd: return "</constraint>";
        case Tag::Traj: return "<trajectory>";
        case Tag::TrajEnd: return "</trajectory>";
        case Tag::BeginAct: return "<|begin_of_action|>";
        case Tag::EndAct: return "<|end_of_action|>";
        case Tag::None: break;
    }
    return "";
}

Tag tag_at(std::string_view s, size_t i) {
    if (i + 1 >= s.size() || s[i] != '<') return Tag::None;
    const std::string_view rest = s.substr(i);
    const auto is = [&](Tag t) { return rest.starts_with(tag_text(t)); };
    switch (s[i + 1]) {
        case 'd': return is(Tag::Desc) ? Tag::Desc : Tag::None;
        case 'c': return is(Tag::Cons) ? Tag::Cons : Tag::None;
        case 't': return is(Tag::Traj) ? Tag::Traj : Tag::None;
        case '/':
            if (is(Tag::DescEnd)) return Tag::DescEnd;
            if (is(Tag::ConsEnd)) return Tag::ConsEnd;
            if (is(Tag::TrajEnd)) return Tag::TrajEnd;
            return Tag::None;
        case '|':
            if (is(Tag::BeginAct)) return Tag::BeginAct;
            if (is(Tag::EndAct)) return Tag::EndAct;
            return Tag::None;
        default: return Tag::None;
    }
}

bool select_at(std::string_view s, size_t i) {
    if (i >= s.size() || s[i] != 'S' || !s.substr(i).starts_with(kSelect)) return false;
    const size_t j = i + kSelect.size();
    return j == s.size() || !is_ident(static_cast<unsigned char>(s[j]));
}

namespace {

// Saturation of the exponent: far beyond any input length, so mantissa digits (which
// shift the magnitude by at most the input size) can never cancel a saturated exponent.
constexpr long long kExpCap = 1'000'000'000'000'000;

bool continues_number(unsigned char c) { return is_ident(c) || c == '.' || c == '+' || c == '-'; }

// from_chars reports result_out_of_range for both overflow and underflow; the decimal
// magnitude of the literal tells them apart. mag = floor(log10 |mantissa|) + exponent.
bool literal_underflows(std::string_view s, size_t int_b, size_t int_e, size_t frac_b, size_t frac_e,
                        long long exp10) {
    long long mag = 0;
    size_t k = int_b;
    while (k < int_e && s[k] == '0') ++k;
    if (k < int_e) {
        mag = static_cast<long long>(int_e - k) - 1;
    } else {
        k = frac_b;
        while (k < frac_e && s[k] == '0') ++k;
        if (k == frac_e) return true;  // all zeros: no overflow possible
        mag = -static_cast<long long>(k - frac_b) - 1;
    }
    return mag + exp10 < 0;
}

}  // namespace

NumberScan scan_number(std::string_view s, size_t i) {
    NumberScan r;
    const size_t n = s.size();
    const auto at = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
    size_t j = i;
    bool neg = false, plus = false;
    if (j < n && (s[j] == '+' || s[j] == '-')) {
        neg = s[j] == '-';
        plus = !neg;
        ++j;
    }
    const size_t int_b = j;
    while (j < n && is_digit(at(j))) ++j;
    const size_t int_e = j;
    size_t frac_b = j, frac_e = j;
    if (j < n && s[j] == '.') {
        frac_b = ++j;
        while (j < n && is_digit(at(j))) ++j;
        frac_e = j;
    }
    if (int_e == int_b && frac_e == frac_b) return r;  // no mantissa digit: "-", ".", "+.e5"
    long long exp10 = 0;
    if (j < n && (s[j] == 'e' || s[j] == 'E')) {
        size_t k = j + 1;
        bool eneg = false;
        if (k < n && (s[k] == '+' || s[k] == '-')) eneg = s[k++] == '-';
        if (k < n && is_digit(at(k))) {
            while (k < n && is_digit(at(k))) {
                exp10 = std::min<long long>(exp10 * 10 + (s[k] - '0'), kExpCap);  // saturate
                ++k;
            }
            if (eneg) exp10 = -exp10;
            j = k;
        }  // else "1e", "1e+": j stays on 'e' and the check below rejects the token
    }
    if (j < n && continues_number(at(j))) return r;

    double v = 0.0;
    const char* first = s.data() + i + (plus ? 1 : 0);  // from_chars takes no leading '+'
    const char* last = s.data() + j;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec == std::errc::result_out_of_range) {
        if (!literal_underflows(s, int_b, int_e, frac_b, frac_e, exp10)) {
            r.status = NumberScan::OutOfRange;
            r.overflow = true;
            return r;
        }
        v = neg ? -0.0 : 0.0;
    } else if (ec != std::errc() || ptr != last) {
        return r;  // cannot happen for a literal of the grammar; kept so no input is trusted
    }
    if (!std::isfinite(v) || std::fabs(v) > kMaxMagnitude) {
        r.status = NumberScan::OutOfRange;
        return r;
    }
    r.status = NumberScan::Ok;
    r.end = j;
    r.value = v;
    return r;
}

}  // namespace cadmate::parse_detail
