// report.md -> report.html: the Markdown subset the reports use, pictures inlined,
// and the page checked in headless Chromium: every image decoded (naturalWidth > 0),
// no console message or error, tables sort on a header click. A screenshot of the
// first screen is kept in <build>/tests/render_browser/.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <regex>

#include "core/error.hpp"
#include "render/gallery.hpp"
#include "render/html.hpp"
#include "render/image.hpp"
#include "render/view.hpp"
#include "render_testing.hpp"
#include "testing/text_file.hpp"

namespace cairn::render {
namespace {

namespace fs = std::filesystem;
using cairn::testing::read_text;

constexpr const char* kChromium = "/usr/bin/chromium";

std::size_t count(const std::string& s, const std::string& what) { return cairn::testing::count_of(s, what); }

// A report folder shaped like the one stats/report.cpp writes (headings, tables with
// inline code and ±, a figure, a missing-picture note), plus a rendered gallery.
fs::path make_report(const std::string& name, std::size_t& n_images) {
  const fs::path dir = testing::fresh_dir(name);
  fs::create_directories(dir / "figures");
  const Snapshot s = testing::rods_snapshot();
  ViewOptions v;
  v.raster.width = 640;
  v.raster.height = 480;
  write_png((dir / "figures" / "cloud.png").string(), render_snapshot(s, v));
  const CloudReference cloud{s.cloud->mass_kg, s.cloud->a_sun_m, Vec3::UnitZ()};
  const Catalogue c = analyze_snapshot(s, cloud, AnalysisParams{});
  GalleryOptions g;
  g.n_largest = 2;
  g.size_px = 200;
  const auto entries = render_gallery(s, c, (dir / "gallery").string(), g);
  n_images = 1 + 2 * entries.size();
  std::string md =
      "# Cairn suite report\n\n"
      "Suite folder: `/tmp/demo`. 3 analysed run(s) of 3 run folder(s).\n\n"
      "## Table 2: planetesimals per cloud\n\n"
      "Mean number of aggregates of ≥ 10 particles per cloud ± 3 standard errors. "
      "`tables/table2_planetesimals_per_cloud.csv`.\n\n"
      "| suite | f | N_p (this suite) | N_p (paper) | n_runs |\n"
      "|---|---|---|---|---|\n"
      "| 1 | 0.8 | 10.5 ± 1.5 | – | 2 |\n"
      "| 1 | 0.4 | 2.0 ± 1.5 | – | 2 |\n"
      "| 2 | 1.2 | 33.0 ± undefined (1 run) | – | 1 |\n\n"
      "## Figures\n\n**Pictures not drawn:** one was missing. Every CSV is still written.\n\n"
      "### The cloud <at the end>\n\nData: `figures/fig_growth_largest.csv`\n\n"
      "![The cloud at the end](figures/cloud.png)\n\n"
      "### Missing\n\n![Not drawn](figures/none.png)\n\n"
      "## Gallery\n\n" + gallery_markdown(entries, "gallery") +
      "- one item with *emphasis*\n- two items with a [link](tables/runs.csv)\n\n"
      "```\nverbatim <code> | not a table\n```\n";
  std::ofstream(dir / "report.md") << md;
  return dir;
}

TEST(Html, MarkdownSubsetAndInlinePictures) {
  std::size_t n_images = 0;
  const fs::path dir = make_report("html_unit", n_images);
  const std::string path = write_html_report((dir / "report.md").string());
  EXPECT_EQ(path, (dir / "report.html").string());
  const std::string html = read_text(path);
  EXPECT_EQ(count(html, "<img "), n_images);
  EXPECT_EQ(count(html, "src=\"data:image/png;base64,"), n_images);
  EXPECT_EQ(count(html, "src=\"figures/"), 0u);   // nothing points at a file
  EXPECT_EQ(count(html, "http://") + count(html, "https://"), 0u);   // no network
  EXPECT_NE(html.find("(picture not found: figures/none.png)"), std::string::npos);
  EXPECT_EQ(count(html, "<table class=\"sortable\""), 2u);
  EXPECT_EQ(count(html, "<th "), 5u + 3u);
  EXPECT_NE(html.find("<h3>The cloud &lt;at the end&gt;</h3>"), std::string::npos);
  EXPECT_NE(html.find("<code>tables/table2_planetesimals_per_cloud.csv</code>"), std::string::npos);
  EXPECT_NE(html.find("<strong>Pictures not drawn:</strong>"), std::string::npos);
  EXPECT_NE(html.find("<li>one item with <em>emphasis</em></li>"), std::string::npos);
  EXPECT_NE(html.find("<a href=\"tables/runs.csv\">link</a>"), std::string::npos);
  EXPECT_NE(html.find("verbatim &lt;code&gt; | not a table"), std::string::npos);
  EXPECT_NE(html.find("<td>10.5 ± 1.5</td>"), std::string::npos);
  EXPECT_NE(html.find("<title>Cairn suite report</title>"), std::string::npos);
  EXPECT_THROW(write_html_report((dir / "nope.md").string()), FileError);
}

// Injected at the top of <head> in a copy of the page: records errors (script errors,
// images that fail) and console.error calls; on load checks every image, clicks the
// first table's N_p header twice and writes the result into the DOM for --dump-dom.
constexpr const char* kCheckScript = R"JS(<script>
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push(e.message || (e.target && e.target.tagName) || 'error'); }, true);
console.error = function () { window.__errors.push('console.error: ' + Array.prototype.join.call(arguments, ' ')); };
window.addEventListener('load', function () {
  var bad = 0, imgs = document.images;
  for (var i = 0; i < imgs.length; i++) if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad++;
  var table = document.getElementById('table-1'), th = table.tHead.rows[0].cells[2];
  function column() { return Array.prototype.map.call(table.tBodies[0].rows, function (r) { return r.cells[2].textContent.split(' ')[0]; }).join(','); }
  th.click(); var up = column(); th.click(); var down = column();
  var out = document.createElement('pre');
  out.id = 'cairn-check';
  out.textContent = 'images=' + imgs.length + ' bad=' + bad + ' errors=' + window.__errors.length +
                    ' up=' + up + ' down=' + down + ' messages=' + window.__errors.join(';');
  document.body.appendChild(out);
});
</script>)JS";

std::string chromium(const fs::path& profile, const std::string& args) {
  return std::string("timeout 180 ") + kChromium +
         " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
         " --disable-component-update --disable-sync --user-data-dir=" + profile.string() + " " + args;
}

TEST(HtmlBrowser, EveryImageDecodesNoConsoleErrorAndTablesSort) {
  if (!fs::exists(kChromium)) GTEST_SKIP() << "chromium not installed (scripts/setup installs it): browser check skipped";
  std::size_t n_images = 0;
  const fs::path dir = make_report("html_browser", n_images);
  // Take out the deliberately missing picture: the page must be clean.
  std::string md = read_text(dir / "report.md");
  md = std::regex_replace(md, std::regex("### Missing\n\n!\\[Not drawn\\]\\(figures/none.png\\)\n\n"), "");
  std::ofstream(dir / "report.md") << md;
  const std::string html = read_text(write_html_report((dir / "report.md").string()));
  std::string checked = html;
  checked.insert(checked.find("<head>") + 6, kCheckScript);
  std::ofstream(dir / "check.html") << checked;

  const fs::path log = dir / "chromium.log";
  const auto dom = testing::run_program(chromium(testing::fresh_dir("chromium_profile_1"),
                                                 "--enable-logging=stderr --v=0 --virtual-time-budget=10000 "
                                                 "--dump-dom file://" + (dir / "check.html").string() +
                                                 " 2>" + log.string()));
  ASSERT_EQ(dom.exit_code, 0) << dom.text;
  std::smatch m;
  const std::regex result(R"(images=(\d+) bad=(\d+) errors=(\d+) up=([^ ]*) down=([^ ]*) messages=(.*))");
  ASSERT_TRUE(std::regex_search(dom.text, m, result)) << dom.text.substr(0, 2000);
  EXPECT_EQ(std::stoul(m[1]), n_images);
  EXPECT_EQ(m[2].str(), "0") << "images that did not decode";
  EXPECT_EQ(m[3].str(), "0") << m[6].str();
  EXPECT_EQ(m[4].str(), "2.0,10.5,33.0");   // numbers by value, not as text
  EXPECT_EQ(m[5].str(), "33.0,10.5,2.0");
  // Chromium logs every console message of the page to stderr as "CONSOLE"; the report has none.
  const std::string chromium_log = read_text(log);
  EXPECT_EQ(count(chromium_log, ":CONSOLE"), 0u) << chromium_log;

  // Screenshot of the first screen of the real page, kept with the test output.
  const fs::path keep = fs::current_path() / "render_browser";
  fs::create_directories(keep);
  const fs::path shot = keep / "report_first_screen.png";
  fs::remove(shot);
  const auto s = testing::run_program(chromium(testing::fresh_dir("chromium_profile_2"),
                                               "--window-size=1280,900 --hide-scrollbars --screenshot=" + shot.string() +
                                               " file://" + (dir / "report.html").string() + " 2>/dev/null"));
  ASSERT_EQ(s.exit_code, 0) << s.text;
  const Image im = read_png(shot.string());
  EXPECT_EQ(im.width, 1280);
  EXPECT_EQ(im.height, 900);
  std::set<std::uint32_t> colours;
  for (int y = 0; y < im.height; y += 7)
    for (int x = 0; x < im.width; x += 7) {
      const Rgb c = im.at(x, y);
      colours.insert((c.r << 16) | (c.g << 8) | c.b);
    }
  EXPECT_GT(colours.size(), 4u) << "the screenshot is blank";
  std::cout << "screenshot: " << shot.string() << "\n";
}

}  // namespace
}  // namespace cairn::render
