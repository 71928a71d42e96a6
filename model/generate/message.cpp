#include "model/generate/message.hpp"

#include "model/common/model_error.hpp"

namespace cadmate::model {

Segments join_text(const Segments& segments) {
    Segments out;
    for (const Segment& s : segments) {
        if (!s.is_image() && !out.empty() && !out.back().is_image()) out.back().text += s.text;
        else out.push_back(s);
    }
    return out;
}

std::string segments_text(const Segments& segments, const std::string& image_text) {
    std::string out;
    for (const Segment& s : segments) out += s.is_image() ? image_text : s.text;
    return out;
}

std::vector<int> TextEncoder::encode(int seq, const Segments& segments) {
    std::string text;
    for (const Segment& s : segments) {
        if (s.is_image())
            throw ModelError("sequence " + std::to_string(seq) + ": an image segment needs a vision-language model "
                             "(this one reads text only)");
        text += s.text;
    }
    return tok_.encode(text);
}

}  // namespace cadmate::model
