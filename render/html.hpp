#pragma once
// report.md -> report.html beside it: the same content, pictures inlined as data:
// URIs, tables sortable by a small inline script; no network access needed.
#include <string>

namespace cairn::render {

// The Markdown subset the reports use: ATX headings, paragraphs, pipe tables,
// bullet and numbered lists, fenced code, images, links, `code`, **bold**, *italic*,
// horizontal rules. Image paths are read relative to `base_dir` and inlined; a
// missing picture becomes a visible note instead of a broken image.
std::string markdown_to_html(const std::string& markdown, const std::string& base_dir, const std::string& title);

// Reads `report_md`, writes report.html (same stem, .html) beside it atomically and
// returns its path. Throws FileError for an unreadable input.
std::string write_html_report(const std::string& report_md);

}  // namespace cairn::render
