#include "render/html.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "render/image.hpp"

namespace cairn::render {

namespace fs = std::filesystem;

namespace {

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

std::string mime_type(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".gif") return "image/gif";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".webp") return "image/webp";
  return "";
}

struct Converter {
  std::string base_dir;

  std::string image(const std::string& alt, const std::string& src) const {
    const fs::path path = fs::path(src).is_absolute() ? fs::path(src) : fs::path(base_dir) / src;
    const std::string mime = mime_type(path);
    std::ifstream f(path, std::ios::binary);
    if (mime.empty() || !f)
      return "<span class=\"missing\">(picture not found: " + escape_markup(src) + ")</span>";
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    return "<img alt=\"" + escape_markup(alt) + "\" title=\"" + escape_markup(src) + "\" src=\"data:" + mime + ";base64," +
           base64(bytes) + "\">";
  }

  // Inline spans: code first (its content is literal), then images, links, bold, italic.
  std::string inline_md(const std::string& s) const {
    std::string out;
    std::size_t i = 0;
    while (i < s.size()) {
      const char c = s[i];
      if (c == '`') {
        const auto end = s.find('`', i + 1);
        if (end != std::string::npos) {
          out += "<code>" + escape_markup(s.substr(i + 1, end - i - 1)) + "</code>";
          i = end + 1;
          continue;
        }
      }
      if ((c == '!' && i + 1 < s.size() && s[i + 1] == '[') || c == '[') {
        const bool is_image = c == '!';
        const std::size_t open = is_image ? i + 1 : i;
        const auto close = s.find("](", open);
        const auto end = close == std::string::npos ? close : s.find(')', close + 2);
        if (close != std::string::npos && end != std::string::npos && s.find('\n', open) > end) {
          const std::string text = s.substr(open + 1, close - open - 1);
          const std::string target = s.substr(close + 2, end - close - 2);
          out += is_image ? image(text, target)
                          : "<a href=\"" + escape_markup(target) + "\">" + inline_md(text) + "</a>";
          i = end + 1;
          continue;
        }
      }
      if (c == '*' && i + 1 < s.size() && s[i + 1] == '*') {
        const auto end = s.find("**", i + 2);
        if (end != std::string::npos) {
          out += "<strong>" + inline_md(s.substr(i + 2, end - i - 2)) + "</strong>";
          i = end + 2;
          continue;
        }
      }
      if (c == '*' && i + 1 < s.size() && s[i + 1] != ' ') {
        const auto end = s.find('*', i + 1);
        if (end != std::string::npos && end > i + 1) {
          out += "<em>" + inline_md(s.substr(i + 1, end - i - 1)) + "</em>";
          i = end + 1;
          continue;
        }
      }
      if (c == '&') out += "&amp;";
      else if (c == '<') out += "&lt;";
      else if (c == '>') out += "&gt;";
      else out += c;
      ++i;
    }
    return out;
  }

  static std::vector<std::string> cells(const std::string& line) {
    std::string t = trim(line);
    if (starts_with(t, "|")) t = t.substr(1);
    if (!t.empty() && t.back() == '|') t.pop_back();
    std::vector<std::string> out;
    std::string cur;
    bool in_code = false;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '`') in_code = !in_code;
      if (t[i] == '\\' && i + 1 < t.size() && t[i + 1] == '|') {
        cur += '|';
        ++i;
      } else if (t[i] == '|' && !in_code) {
        out.push_back(trim(cur));
        cur.clear();
      } else {
        cur += t[i];
      }
    }
    out.push_back(trim(cur));
    return out;
  }

  static bool is_separator(const std::string& line) {
    const std::string t = trim(line);
    if (t.find('-') == std::string::npos || t.find('|') == std::string::npos) return false;
    return t.find_first_not_of("|-: ") == std::string::npos;
  }

  std::string convert(const std::string& md) const {
    std::vector<std::string> lines;
    {
      std::istringstream in(md);
      std::string l;
      while (std::getline(in, l)) {
        if (!l.empty() && l.back() == '\r') l.pop_back();
        lines.push_back(l);
      }
    }
    std::string out, para;
    auto flush_para = [&] {
      if (!trim(para).empty()) out += "<p>" + inline_md(trim(para)) + "</p>\n";
      para.clear();
    };
    std::size_t table_count = 0;
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const std::string& line = lines[k];
      const std::string t = trim(line);
      if (t.empty()) {
        flush_para();
        continue;
      }
      if (starts_with(t, "```")) {
        flush_para();
        out += "<pre><code>";
        for (++k; k < lines.size() && !starts_with(trim(lines[k]), "```"); ++k) out += escape_markup(lines[k]) + "\n";
        out += "</code></pre>\n";
        continue;
      }
      if (t[0] == '#') {
        const auto level = t.find_first_not_of('#');
        if (level != std::string::npos && level <= 6 && t[level] == ' ') {
          flush_para();
          const std::string text = trim(t.substr(level));
          const std::string h = "h" + std::to_string(level);
          out += "<" + h + ">" + inline_md(text) + "</" + h + ">\n";
          continue;
        }
      }
      if (t == "---" || t == "***" || t == "___") {
        flush_para();
        out += "<hr>\n";
        continue;
      }
      if (t[0] == '|' && k + 1 < lines.size() && is_separator(lines[k + 1])) {
        flush_para();
        const std::vector<std::string> head = cells(t);
        out += "<table class=\"sortable\" id=\"table-" + std::to_string(++table_count) + "\">\n<thead><tr>";
        for (const std::string& h : head) out += "<th title=\"click to sort\">" + inline_md(h) + "</th>";
        out += "</tr></thead>\n<tbody>\n";
        for (k += 2; k < lines.size() && starts_with(trim(lines[k]), "|"); ++k) {
          std::vector<std::string> row = cells(lines[k]);
          row.resize(head.size());
          out += "<tr>";
          for (const std::string& c : row) out += "<td>" + inline_md(c) + "</td>";
          out += "</tr>\n";
        }
        --k;
        out += "</tbody>\n</table>\n";
        continue;
      }
      const bool bullet = starts_with(t, "- ") || starts_with(t, "* ") || starts_with(t, "+ ");
      const auto dot = t.find(". ");
      const bool numbered = dot != std::string::npos && dot > 0 && t.find_first_not_of("0123456789") == dot;
      if (bullet || numbered) {
        flush_para();
        const std::string tag = bullet ? "ul" : "ol";
        out += "<" + tag + ">\n";
        for (; k < lines.size(); ++k) {
          const std::string u = trim(lines[k]);
          const auto d = u.find(". ");
          const bool b = starts_with(u, "- ") || starts_with(u, "* ") || starts_with(u, "+ ");
          const bool n = d != std::string::npos && d > 0 && u.find_first_not_of("0123456789") == d;
          if (bullet ? !b : !n) {
            if (!u.empty() && (lines[k][0] == ' ' || lines[k][0] == '\t') && out.size() > 6) {
              // Continuation of the previous item: append before its closing tag.
              out.insert(out.size() - 6, " " + inline_md(u));
              continue;
            }
            break;
          }
          out += "<li>" + inline_md(trim(u.substr(bullet ? 2 : d + 2))) + "</li>\n";
        }
        --k;
        out += "</" + tag + ">\n";
        continue;
      }
      para += (para.empty() ? "" : "\n") + t;
    }
    flush_para();
    return out;
  }
};

// Click a header to sort by that column (numbers by value, ignoring a trailing
// "± ..." or unit; text otherwise; non-numbers after numbers); click again to reverse.
constexpr const char* kSortScript = R"JS(
(function () {
  function key(text) {
    var m = text.replace(/\u2212/g, '-').match(/^\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)/);
    return m ? { num: true, v: parseFloat(m[1]) } : { num: false, v: text.trim().toLowerCase() };
  }
  function compare(a, b) {
    if (a.num && b.num) return a.v - b.v;
    if (a.num !== b.num) return a.num ? -1 : 1;
    return a.v < b.v ? -1 : a.v > b.v ? 1 : 0;
  }
  function sortBy(table, col, th) {
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    var dir = th.getAttribute('aria-sort') === 'ascending' ? -1 : 1;
    var keyed = rows.map(function (r, i) {
      var cell = r.cells[col];
      return { row: r, i: i, k: key(cell ? cell.textContent : '') };
    });
    keyed.sort(function (a, b) { return dir * compare(a.k, b.k) || a.i - b.i; });
    keyed.forEach(function (e) { body.appendChild(e.row); });
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (c) { c.removeAttribute('aria-sort'); });
    th.setAttribute('aria-sort', dir === 1 ? 'ascending' : 'descending');
  }
  Array.prototype.forEach.call(document.querySelectorAll('table.sortable'), function (table) {
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th, col) {
      th.addEventListener('click', function () { sortBy(table, col, th); });
    });
  });
})();
)JS";

constexpr const char* kStyle = R"CSS(
body { font-family: system-ui, sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em; color: #1b1b1f; line-height: 1.45; }
h1, h2, h3 { line-height: 1.2; } h2 { border-bottom: 1px solid #ccd; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: 1em 0; font-size: .92em; }
th, td { border: 1px solid #c8c8d0; padding: .3em .6em; text-align: left; vertical-align: top; }
th { background: #eef0f6; cursor: pointer; user-select: none; }
th[aria-sort=ascending]::after { content: " \25B2"; } th[aria-sort=descending]::after { content: " \25BC"; }
tbody tr:nth-child(even) { background: #f8f8fb; }
img { max-width: 100%; height: auto; border: 1px solid #dde; }
code { background: #f0f0f4; padding: 0 .2em; border-radius: 3px; }
pre { background: #f0f0f4; padding: .8em; overflow-x: auto; }
.missing { color: #a33; font-style: italic; }
)CSS";

}  // namespace

std::string markdown_to_html(const std::string& markdown, const std::string& base_dir, const std::string& title) {
  const Converter conv{base_dir};
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                     "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
                     escape_markup(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  html += conv.convert(markdown);
  html += "<script>" + std::string(kSortScript) + "</script>\n</body>\n</html>\n";
  return html;
}

std::string write_html_report(const std::string& report_md) {
  std::ifstream f(report_md, std::ios::binary);
  if (!f) throw FileError(report_md, "", "cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  const fs::path md(report_md);
  const fs::path html = md.parent_path() / (md.stem().string() + ".html");
  std::string title = "Cairn report";
  {
    std::istringstream in(ss.str());
    std::string line;
    while (std::getline(in, line))
      if (starts_with(line, "# ")) {
        title = trim(line.substr(2));
        break;
      }
  }
  const std::string base = md.parent_path().empty() ? "." : md.parent_path().string();
  write_text_file_atomically(html.string(), markdown_to_html(ss.str(), base, title));
  return html.string();
}

}  // namespace cairn::render
