#pragma once
// One function per subcommand; each lives in its own cmd_<name>.cpp and
// registers the subcommand with its options and a callback. Callbacks throw
// cairn::Error on bad input; main() prints it as one line and exits non-zero.
#include <CLI/CLI.hpp>

namespace cairn::cli {

// Exit codes of every command (docs/cli.md "Exit codes").
inline constexpr int kExitError = 1;     // bad input, a file that cannot be read or written
inline constexpr int kExitUsage = 2;     // the command line itself: unknown option, bad value
inline constexpr int kExitInternal = 3;  // a bug in Cairn ("internal error: ...")
// 128 + N: stopped by signal N (run, suite: after a final snapshot).

void add_inspect_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_shape_command(CLI::App& app);
void add_suite_command(CLI::App& app);
void add_report_command(CLI::App& app);
void add_convert_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_docs_command(CLI::App& app);  // needs the root app: call it on the root

}  // namespace cairn::cli
