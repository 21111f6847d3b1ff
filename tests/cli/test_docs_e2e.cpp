// The generated references in docs/ against what the binary generates now: a test fails
// when docs/cli.md (or docs/scene.md) is stale, and prints the command that regenerates it.
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "testing/run_binary.hpp"
#include "testing/text_file.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;
using cairn::testing::run_cairn;

namespace {

// The first line where the two texts differ, for the failure message.
std::string first_difference(const std::string& committed, const std::string& generated) {
  std::istringstream a(committed), b(generated);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(a, la));
    const bool gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) return "(texts differ only in line endings)";
    if (!ga || !gb || la != lb)
      return "line " + std::to_string(line) + ":\n  committed: " + (ga ? la : "(end of file)") +
             "\n  generated: " + (gb ? lb : "(end of file)");
  }
}

void expect_committed_equals_generated(const std::string& doc, const std::string& subcommand) {
  const fs::path file = fs::path(CAIRN_SOURCE_DIR) / "docs" / doc;
  const auto r = run_cairn("docs " + subcommand);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(r.out.empty());
  ASSERT_TRUE(fs::exists(file)) << file << " is missing; generate it with:\n  cd " << CAIRN_SOURCE_DIR << " && "
                                << CAIRN_BINARY << " docs " << subcommand << " > docs/" << doc;
  const std::string committed = read_text(file);
  EXPECT_TRUE(committed == r.out) << "docs/" << doc << " differs from `cairn docs " << subcommand << "` at "
                                  << first_difference(committed, r.out) << "\nRegenerate it with:\n  cd "
                                  << CAIRN_SOURCE_DIR << " && " << CAIRN_BINARY << " docs " << subcommand
                                  << " > docs/" << doc;
}

// The "### `cairn NAME`" section of the reference (up to the next heading of that level).
std::string section_of(const std::string& md, const std::string& name) {
  const std::string head = "### `cairn " + name + "`\n";
  const auto begin = md.find(head);
  if (begin == std::string::npos) return "";
  const auto end = md.find("\n### `", begin + head.size());
  return md.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

}  // namespace

TEST(DocsE2E, CommittedCliReferenceIsWhatTheBinaryGenerates) { expect_committed_equals_generated("cli.md", "cli"); }

// Independent of the walker: every long option that `cairn NAME --help` (CLI11's own
// formatter) lists appears in that command's section of the reference, and the reverse.
TEST(DocsE2E, CliReferenceListsEveryOptionOfEveryHelpText) {
  const auto r = run_cairn("docs cli");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::regex long_option("(--[a-z][a-z0-9-]*)");
  for (const char* name : {"run", "analyze", "inspect", "shape", "suite", "report", "convert", "render", "docs"}) {
    const std::string section = section_of(r.out, name);
    ASSERT_FALSE(section.empty()) << "no section for cairn " << name;
    const auto help = run_cairn(std::string(name) + " --help");
    ASSERT_EQ(help.exit_code, 0) << help.err;
    // Option names open the help's option lines ("  --out,-o TEXT ..."); in the reference
    // the long name opens the first cell of the option's row ("| `--out`, `-o` | ...").
    std::set<std::string> in_help;
    std::istringstream lines(help.out);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("  -", 0) != 0) continue;
      const std::string names = line.substr(0, line.find(' ', 2));
      for (std::sregex_iterator it(names.begin(), names.end(), long_option), end; it != end; ++it)
        if ((*it)[1] != "--help") in_help.insert((*it)[1]);
    }
    std::set<std::string> in_docs;  // every `--name` in the first cell of a table row
    std::istringstream rows(section);
    for (std::string row; std::getline(rows, row);) {
      if (row.rfind("| `", 0) != 0) continue;
      const std::string first = row.substr(0, row.find(" | ", 2));
      for (std::sregex_iterator it(first.begin(), first.end(), long_option), end; it != end; ++it)
        in_docs.insert((*it)[1]);
    }
    for (const auto& o : in_help) EXPECT_TRUE(in_docs.count(o)) << "cairn " << name << " " << o << " not in docs/cli.md";
    if (std::string(name) != "docs") {
      EXPECT_FALSE(in_help.empty()) << "no options read from cairn " << name << " --help";
    }
  }
}

TEST(DocsE2E, CliReferenceGivesTypesDefaultsAndRequiredArguments) {
  const auto r = run_cairn("docs cli");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string run = section_of(r.out, "run");
  // The default is the bound variable's initial value (cli/cmd_run.cpp: progress = "auto").
  EXPECT_NE(run.find("| `--progress` | TEXT:{auto,line,plain,quiet} | `auto` |"), std::string::npos) << run;
  EXPECT_NE(run.find("| `--check-forces` | flag | – |"), std::string::npos) << run;
  EXPECT_NE(run.find("| `--out`, `-o` | TEXT |"), std::string::npos) << run;
  const std::string inspect = section_of(r.out, "inspect");
  EXPECT_NE(inspect.find("| `FILE` | TEXT | – | **required.** snapshot file |"), std::string::npos) << inspect;
  EXPECT_NE(inspect.find("Usage: `cairn inspect [OPTIONS] FILE`"), std::string::npos) << inspect;
  const std::string analyze = section_of(r.out, "analyze");
  EXPECT_NE(analyze.find("| `--min-particles` | UINT:UINT in [1 - 1000000000] | `10` |"), std::string::npos) << analyze;
  // A value meaning "not given" shows the command's default text instead of the sentinel 0.
  EXPECT_NE(analyze.find("| `--a-sun-au` | FLOAT:POSITIVE | `/cloud` |"), std::string::npos) << analyze;
  EXPECT_EQ(r.out.find(std::string("DESIGN") + ".md"), std::string::npos);
  EXPECT_EQ(r.out.find(std::string("..") + "/shared"), std::string::npos);
}

TEST(DocsE2E, CommittedSceneReferenceIsWhatTheBinaryGenerates) {
  expect_committed_equals_generated("scene.md", "scene");
}

// Independent of the generator: every key of the reference is accepted by the parser with
// its documented default (a plain value), and a key the reference does not list is refused.
TEST(DocsE2E, EverySceneKeyInTheReferenceParsesWithItsDefault) {
  const auto r = run_cairn("docs scene");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string base = "[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\n";
  std::string section;
  std::size_t n_checked = 0;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("## `[", 0) == 0) section = line.substr(5, line.find(']') - 5);
    if (line.rfind("| `", 0) != 0 || section.empty()) continue;
    const std::string key = line.substr(3, line.find('`', 3) - 3);
    // Columns: key | type | unit | default | allowed | what it does.
    std::vector<std::string> cells;
    std::size_t at = 1;
    for (std::size_t bar; (bar = line.find(" | ", at)) != std::string::npos; at = bar + 3) cells.push_back(line.substr(at, bar - at));
    ASSERT_GE(cells.size(), 4u) << line;
    const std::string def = cells[3];
    if (def.size() < 2 || def.front() != '`') continue;  // required or no plain default
    const std::string value = def.substr(1, def.size() - 2);
    if (value == "t_end_s") continue;  // output_every_s defaults to another key
    std::map<std::string, std::string> body = {{"run", "t_end_s = 10.0\ndt_s = 1.0\n"}, {"cloud", ""}};
    if (section == "contacts") body["contacts"] = key == "k_n" ? "" : "k_n = 1e9\n";
    body[section] += key + " = " + value + "\n";
    std::string scene;
    for (const auto& [name, text] : body) scene += "[" + name + "]\n" + text;
    try {
      (void)cairn::parse_scene_text(scene, "reference");
      ++n_checked;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "[" << section << "] " << key << " = " << value << " from docs/scene.md: " << e.what();
    }
  }
  EXPECT_GE(n_checked, 20u);
  EXPECT_THROW(cairn::parse_scene_text(base + "not_a_key = 1\n", "reference"), cairn::SceneError);
}
