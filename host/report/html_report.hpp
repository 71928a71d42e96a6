// The static HTML page of `cadmate report`: a summary, then one table row per rollout
// (reward, components, passed, first contact, errors, its images), sortable by clicking a
// column header (a few lines of inline vanilla JS; no network, no framework). Opens from
// the file system in any browser.
#pragma once

#include <string>
#include <vector>

#include "report/report_rows.hpp"

namespace cadmate {

struct ReportPage {
    std::string title = "CADMATE rollouts";
    std::string rewards_path, dataset_path;  // shown in the header
    std::vector<ReportRow> rows;
    std::vector<std::string> notes;          // shown under the summary (e.g. "images for the first 200 rows")
};

std::string render_html(const ReportPage& page);

// &, <, >, ", ' escaped: every string from the input (ids, model text in errors) goes
// through this.
std::string html_escape(const std::string& s);

}  // namespace cadmate
