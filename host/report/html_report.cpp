// HTML generation for the report. Each sortable cell carries its sort key in data-v (the
// number itself, or the text), so sorting never parses what is displayed.
#include "report/html_report.hpp"

#include <fmt/format.h>

namespace cadmate {
namespace {

constexpr const char* kStyle = R"(body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;font-size:13px}
th,td{border:1px solid #ccc;padding:4px 6px;vertical-align:top}
th{background:#f0f0f0;position:sticky;top:0}
th.sort{cursor:pointer;user-select:none}
th.sort:after{content:" \2195";color:#999}
th[data-dir=asc]:after{content:" \2191";color:#000}
th[data-dir=desc]:after{content:" \2193";color:#000}
td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.fail td.passed{color:#b00}
tr.pass td.passed{color:#070}
tr.bad{background:#fff3f3}
td.errors{max-width:28em;font-size:11px;color:#700}
td.imgs img{width:128px;height:128px;border:1px solid #ddd;margin:1px}
td.imgs img[alt="first contact"]{border-color:#e61414}
.contact{color:#b00}
)";

// Click a header: sort the rows by that column's data-v (numeric or text), toggling
// descending / ascending. Stable: ties keep their current order.
constexpr const char* kScript = R"(document.querySelectorAll('th.sort').forEach(function (th) {
  th.addEventListener('click', function () {
    var body = document.getElementById('rows'), col = th.cellIndex, numeric = th.dataset.type === 'num';
    var dir = th.dataset.dir === 'desc' ? 'asc' : 'desc';
    document.querySelectorAll('th.sort').forEach(function (h) { delete h.dataset.dir; });
    th.dataset.dir = dir;
    var rows = Array.prototype.slice.call(body.rows).map(function (r, i) { return [r, i]; });
    rows.sort(function (a, b) {
      var x = a[0].cells[col].dataset.v, y = b[0].cells[col].dataset.v;
      var c = numeric ? parseFloat(x) - parseFloat(y) : x.localeCompare(y);
      if (dir === 'desc') c = -c;
      return c !== 0 ? c : a[1] - b[1];
    });
    rows.forEach(function (r) { body.appendChild(r[0]); });
  });
});
)";

std::string numcell(double v, bool scored, const char* cls = "num") {
    // Unscored rows sort below every score in descending order.
    if (!scored) return fmt::format("<td class=\"{}\" data-v=\"-1e300\">&ndash;</td>", cls);
    return fmt::format("<td class=\"{}\" data-v=\"{:.17g}\">{:.4f}</td>", cls, v, v);
}

}  // namespace

std::string html_escape(const std::string& s) {
    std::string o;
    o.reserve(s.size());
    for (char c : s) switch (c) {
            case '&': o += "&amp;"; break;
            case '<': o += "&lt;"; break;
            case '>': o += "&gt;"; break;
            case '"': o += "&quot;"; break;
            case '\'': o += "&#39;"; break;
            default: o += c;
        }
    return o;
}

std::string render_html(const ReportPage& page) {
    size_t scored = 0, passed = 0;
    double sum = 0;
    for (const ReportRow& r : page.rows)
        if (r.scored) ++scored, sum += r.reward, passed += r.passed;
    std::string h;
    h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
    h += "<title>" + html_escape(page.title) + "</title>\n<style>\n" + kStyle + "</style>\n</head>\n<body>\n";
    h += "<h1>" + html_escape(page.title) + "</h1>\n<p>";
    if (!page.rewards_path.empty()) h += "Rewards: <code>" + html_escape(page.rewards_path) + "</code>. ";
    if (!page.dataset_path.empty()) h += "Dataset: <code>" + html_escape(page.dataset_path) + "</code>. ";
    h += fmt::format("{} rollouts, {} scored, mean reward {:.4f}, pass rate {:.1f}%.</p>\n", page.rows.size(), scored,
                     scored ? sum / double(scored) : 0.0, scored ? 100.0 * double(passed) / double(scored) : 0.0);
    for (const auto& n : page.notes) h += "<p>" + html_escape(n) + "</p>\n";
    h += "<p>Click a column header to sort (again to reverse). Images: reference view (A.1), then the final state "
         "from the three standard views (azimuth 45, 135, 315 degrees), then, for a rollout that collided, the pose "
         "of its first contact (view 45) with the collision in red.</p>\n";
    h += "<table>\n<thead><tr>"
         "<th class=\"sort\" data-type=\"num\">line</th>"
         "<th class=\"sort\" data-type=\"text\">assembly</th>"
         "<th class=\"sort\" data-type=\"text\">group</th>"
         "<th class=\"sort\" data-type=\"num\">rollout</th>"
         "<th class=\"sort\" data-type=\"num\" id=\"reward\">reward</th>"
         "<th class=\"sort\" data-type=\"num\">spatial R_s</th>"
         "<th class=\"sort\" data-type=\"num\">collision-free R_p</th>"
         "<th class=\"sort\" data-type=\"num\">format R_f</th>"
         "<th class=\"sort\" data-type=\"num\">advantage</th>"
         "<th class=\"sort\" data-type=\"num\">passed</th>"
         "<th class=\"sort\" data-type=\"text\">first contact</th>"
         "<th>errors</th><th>images</th></tr></thead>\n<tbody id=\"rows\">\n";
    for (const ReportRow& r : page.rows) {
        const char* cls = !r.scored ? "bad" : r.passed ? "pass" : "fail";
        h += fmt::format("<tr class=\"row {}\" data-line=\"{}\">", cls, r.line);
        h += fmt::format("<td class=\"num\" data-v=\"{}\">{}</td>", r.line, r.line);
        h += "<td data-v=\"" + html_escape(r.assembly) + "\">" + html_escape(r.assembly) + "</td>";
        h += "<td data-v=\"" + html_escape(r.group) + "\">" + html_escape(r.group) + "</td>";
        h += fmt::format("<td class=\"num\" data-v=\"{}\">{}</td>", r.rollout, r.rollout);
        h += numcell(r.reward, r.scored, "num reward");
        h += numcell(r.spatial, r.scored);
        h += numcell(r.collision_free, r.scored);
        h += numcell(r.format, r.scored);
        h += numcell(r.advantage, r.scored);
        h += fmt::format("<td class=\"passed\" data-v=\"{}\">{}</td>", r.scored ? (r.passed ? 1 : 0) : -1,
                         r.scored ? (r.passed ? "yes" : "no") : "&ndash;");
        std::string contact = r.first_contact.empty() ? (r.collisions == "off" ? "(collisions off)" : "none")
                                                      : r.first_contact;
        h += "<td class=\"contact\" data-v=\"" + html_escape(r.first_contact) + "\">" + html_escape(contact) + "</td>";
        h += "<td class=\"errors\">";
        const size_t shown = std::min<size_t>(r.errors.size(), 5);
        for (size_t i = 0; i < shown; ++i) h += html_escape(r.errors[i]) + "<br>";
        if (r.errors.size() > shown) h += fmt::format("&hellip; {} more", r.errors.size() - shown);
        h += "</td><td class=\"imgs\">";
        auto img = [&](const std::string& src, const std::string& alt) {
            h += "<a href=\"" + html_escape(src) + "\"><img loading=\"lazy\" src=\"" + html_escape(src) + "\" alt=\"" +
                 html_escape(alt) + "\"></a>";
        };
        if (!r.reference_image.empty()) img(r.reference_image, "reference view");
        for (const auto& s : r.images) img(s, "final state");
        if (!r.contact_image.empty()) img(r.contact_image, "first contact");
        h += "</td></tr>\n";
    }
    h += "</tbody>\n</table>\n<script>\n";
    h += kScript;
    h += "</script>\n</body>\n</html>\n";
    return h;
}

}  // namespace cadmate
