// cairn: the command-line front end. Every stage is a subcommand.
#include <cstdio>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "cli/provenance.hpp"
#include "core/error.hpp"
#include "core/version.hpp"

int main(int argc, char** argv) {
  cairn::cli::set_command_line(argc, argv);
  CLI::App app{
      "Cairn: simulate the collapse of pebble clouds into planetesimals with a tree-gravity\n"
      "soft-sphere DEM, and turn snapshots into catalogues, statistics and the paper's tables.\n\n"
      "Typical chain:  cairn run SCENE --out RUN  ->  cairn analyze RUN  ->  cairn report SUITE\n"
      "Every command exits 0 on success and non-zero with one line on standard error."};
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", cairn::version_line());

  cairn::cli::add_run_command(app);
  cairn::cli::add_analyze_command(app);
  cairn::cli::add_inspect_command(app);
  cairn::cli::add_shape_command(app);
  cairn::cli::add_suite_command(app);
  cairn::cli::add_report_command(app);
  cairn::cli::add_convert_command(app);
  cairn::cli::add_render_command(app);
  cairn::cli::add_docs_command(app);

  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      std::cout << app.help();
      return 0;
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const cairn::Error& e) {
    std::cerr << "cairn: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "cairn: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
