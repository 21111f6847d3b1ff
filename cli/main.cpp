// cairn: the command-line front end. Every stage is a subcommand.
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "cli/provenance.hpp"
#include "core/error.hpp"
#include "core/version.hpp"

namespace {

// "cairn: MESSAGE (see `cairn SUB --help`)": the subcommand whose options were being read.
std::string help_pointer(const CLI::App& app) {
  std::string path = "cairn";
  const CLI::App* at = &app;
  for (;;) {
    const auto subs = at->get_subcommands();
    if (subs.empty()) break;
    at = subs.front();
    path += " " + at->get_name();
  }
  return "(see `" + path + " --help`)";
}

}  // namespace

int main(int argc, char** argv) {
  cairn::cli::set_command_line(argc, argv);
  // A file-size limit (ulimit -f) makes the write fail with EFBIG, reported as a clear
  // error by the writers, instead of killing the process silently with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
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
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {  // a command's own exit code (128 + signal), already reported
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    // One line, like every other error; CLI11's own exit codes (100+) are not used.
    std::cerr << "cairn: " << e.what() << " " << help_pointer(app) << "\n";
    return cairn::cli::kExitUsage;
  } catch (const cairn::Error& e) {
    std::cerr << "cairn: " << e.what() << "\n";
    return cairn::cli::kExitError;
  } catch (const std::filesystem::filesystem_error& e) {  // e.g. a read-only or vanished folder
    std::cerr << "cairn: " << e.path1().string() << ": " << e.code().message() << "\n";
    return cairn::cli::kExitError;
  } catch (const std::bad_alloc&) {
    std::cerr << "cairn: out of memory (the input asks for more memory than this machine can give)\n";
    return cairn::cli::kExitError;
  } catch (const std::exception& e) {
    std::cerr << "cairn: internal error: " << e.what() << "\n";
    return cairn::cli::kExitInternal;
  }
  return 0;
}
