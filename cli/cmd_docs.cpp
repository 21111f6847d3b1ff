// `cairn docs cli` and `cairn docs scene`: the generated references docs/cli.md and
// docs/scene.md, printed from the command definitions and the scene parser themselves.
#include <iostream>

#include "cli/cli_reference.hpp"
#include "cli/commands.hpp"
#include "cli/scene_reference.hpp"

namespace cairn::cli {

void add_docs_command(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "docs", R"help(Print a generated reference in Markdown: `cairn docs cli` (docs/cli.md, every subcommand and
option) or `cairn docs scene` (docs/scene.md, every scene key). tests/cli/test_docs_e2e.cpp
fails when the committed files differ from this output.)help");
  sub->require_subcommand(1);
  auto* cli = sub->add_subcommand("cli", "the command-line reference (docs/cli.md)");
  cli->callback([&app] { std::cout << cli_reference_markdown(app); });
  auto* scene = sub->add_subcommand("scene", "the scene-file reference (docs/scene.md), from the scene parser");
  scene->callback([] { std::cout << scene_reference_markdown(); });
}

}  // namespace cairn::cli
