#include "data/assembly_json.hpp"

#include <cmath>

#include "data/errors.hpp"

namespace cadmate::detail {
namespace {

using json = nlohmann::json;

// A short rendering of a JSON value for messages.
std::string show(const json& v) {
    std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

class Parser {
public:
    explicit Parser(const std::string& file) : file_(file) {}

    [[noreturn]] void fail(const std::string& where, const std::string& msg) const { throw DataError(file_, where, msg); }

    const json* optional(const json& obj, const char* key) const {
        const auto it = obj.find(key);
        return it == obj.end() ? nullptr : &*it;
    }
    const json& required(const json& obj, const char* key, const std::string& obj_where) const {
        const json* v = optional(obj, key);
        if (!v) fail(field(obj_where, key), "missing (required field)");
        return *v;
    }
    static std::string field(const std::string& obj_where, const char* key) {
        return obj_where.empty() ? std::string(key) : obj_where + "." + key;
    }
    std::string string(const json& v, const std::string& where) const {
        if (!v.is_string()) fail(where, "expected a string, got " + show(v));
        return v.get<std::string>();
    }
    double number(const json& v, const std::string& where) const {
        if (!v.is_number()) fail(where, "expected a finite number, got " + show(v));
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail(where, "expected a finite number, got " + show(v));
        return d;
    }
    Pose pose(const json& v, const std::string& where) const {
        if (!v.is_array()) fail(where, "expected an array of 6 numbers, got " + show(v));
        if (v.size() != 6) fail(where, "expected 6 numbers [tx, ty, tz, rx, ry, rz], got " + std::to_string(v.size()));
        Pose p{};
        for (size_t k = 0; k < 6; ++k) p[k] = number(v[k], where + "[" + std::to_string(k) + "]");
        return p;
    }

    Part part(const json& v, const std::string& where) const {
        if (!v.is_object()) fail(where, "expected an object, got " + show(v));
        Part p;
        p.id = string(required(v, "id", where), field(where, "id"));
        p.mesh_path = string(required(v, "mesh", where), field(where, "mesh"));
        p.initial_pose = pose(required(v, "initial_pose", where), field(where, "initial_pose"));
        p.final_pose = pose(required(v, "final_pose", where), field(where, "final_pose"));
        if (const json* t = optional(v, "trajectory")) {
            const std::string tw = field(where, "trajectory");
            if (!t->is_array()) fail(tw, "expected an array of actions (arrays of 6 numbers), got " + show(*t));
            p.has_trajectory = true;
            p.trajectory.reserve(t->size());
            for (size_t i = 0; i < t->size(); ++i) p.trajectory.push_back(pose((*t)[i], tw + "[" + std::to_string(i) + "]"));
        }
        return p;
    }

    Assembly assembly(const json& j, std::string* id_out) const {
        if (!j.is_object()) fail("", "expected a JSON object at the top level, got " + show(j));
        Assembly a;
        const std::string format = string(required(j, "format", ""), "format");
        if (format != kAssemblyFormat)
            fail("format", std::string("expected \"") + kAssemblyFormat + "\", got " + show(json(format)));
        a.id = string(required(j, "id", ""), "id");
        if (id_out) *id_out = a.id;
        a.base = string(required(j, "base", ""), "base");
        const json& parts = required(j, "parts", "");
        if (!parts.is_array()) fail("parts", "expected an array of parts, got " + show(parts));
        a.parts.reserve(parts.size());
        for (size_t i = 0; i < parts.size(); ++i) a.parts.push_back(part(parts[i], "parts[" + std::to_string(i) + "]"));
        if (const json* o = optional(j, "order")) {
            if (!o->is_array()) fail("order", "expected an array of part ids, got " + show(*o));
            a.has_order = true;
            for (size_t i = 0; i < o->size(); ++i) a.order.push_back(string((*o)[i], "order[" + std::to_string(i) + "]"));
        }
        if (const json* im = optional(j, "images")) {
            if (!im->is_object()) fail("images", "expected an object of name -> path strings, got " + show(*im));
            for (const auto& [k, v] : im->items()) a.images[k] = string(v, "images." + k);
        }
        // Extra fields (notes, source, checks, ...) are allowed; of them only the overlap flag
        // is kept, because tests of clean ground truth need to skip flagged assemblies.
        if (const json* c = optional(j, "checks"); c && c->is_object()) {
            if (const json* f = optional(*c, "overlap_flag")) {
                if (!f->is_boolean()) fail("checks.overlap_flag", "expected true or false, got " + show(*f));
                a.overlap_flag = f->get<bool>();
            }
        }
        return a;
    }

private:
    const std::string& file_;
};

}  // namespace

std::string text_position(const std::string& text, size_t byte) {
    size_t line = 1, col = 1;
    for (size_t i = 0; i < byte && i < text.size(); ++i) {
        if (text[i] == '\n') {
            ++line;
            col = 1;
        } else {
            ++col;
        }
    }
    return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

Assembly assembly_from_json_text(const std::string& text, const std::string& file, std::string* id_out) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error& e) {
        // nlohmann's message repeats the position; keep only what went wrong.
        std::string msg = e.what();
        if (const size_t c = msg.find(": ", msg.find("parse error")); c != std::string::npos) msg = msg.substr(c + 2);
        throw DataError(file, text_position(text, e.byte > 0 ? e.byte - 1 : 0), "invalid JSON: " + msg);
    } catch (const json::exception& e) {
        throw DataError(file, "", std::string("invalid JSON: ") + e.what());
    }
    return Parser(file).assembly(j, id_out);
}

nlohmann::ordered_json assembly_to_json(const Assembly& a) {
    using oj = nlohmann::ordered_json;
    oj j;
    j["format"] = kAssemblyFormat;
    j["id"] = a.id;
    j["base"] = a.base;
    oj parts = oj::array();
    for (const Part& p : a.parts) {
        oj q;
        q["id"] = p.id;
        q["mesh"] = p.mesh_path;
        q["initial_pose"] = p.initial_pose;
        q["final_pose"] = p.final_pose;
        if (p.has_trajectory) {
            oj t = oj::array();
            for (const Action& act : p.trajectory) t.push_back(act);
            q["trajectory"] = std::move(t);
        }
        parts.push_back(std::move(q));
    }
    j["parts"] = std::move(parts);
    if (a.has_order) j["order"] = a.order;
    if (!a.images.empty()) j["images"] = a.images;
    if (a.overlap_flag) j["checks"] = oj{{"overlap_flag", true}};
    return j;
}

}  // namespace cadmate::detail
