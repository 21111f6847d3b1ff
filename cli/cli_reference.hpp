#pragma once
// The command-line reference (docs/cli.md) generated from the CLI11 definitions
// themselves: every subcommand, positional and option with its type, default and help.
#include <string>

#include <CLI/CLI.hpp>

namespace cairn::cli {

// The command that regenerates docs/cli.md, quoted at the top of the file.
inline constexpr const char* cli_reference_command = "build/release/cli/cairn docs cli > docs/cli.md";

// Markdown for `root` and all its subcommands (recursively), in declaration order.
// Captures each option's default from its bound variable, so call it before parsing
// changes those variables (the `docs` callback runs before any other command's).
std::string cli_reference_markdown(CLI::App& root);

}  // namespace cairn::cli
