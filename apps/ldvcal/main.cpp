// ldvcal: command-line front end (SPEC §4). All errors end here as one line on stderr and a
// non-zero exit status; the library itself never prints and never exits.

#include <exception>
#include <iostream>

#include "commands.h"
#include "ldvcal/core/allocator_tuning.h"
#include "ldvcal/core/error.h"

int main(int argc, char** argv) {
  ldvcal::UseTransparentHugePages(argv);  // re-executes itself once (allocator_tuning.h)
  ldvcal::TuneAllocatorForLargeBatches();
  CLI::App app{"ldvcal: calibrate a Janus laser Doppler velocimeter against a strapdown INS "
               "with DGPS as the reference (batch least squares, and the paper's filters)"};
  app.require_subcommand(1);
  int exit_code = 0;
  ldvcal::cli::AddSimulateCommand(app, &exit_code);
  ldvcal::cli::AddCalibrateCommand(app, &exit_code);
  ldvcal::cli::AddDeadreckonCommand(app, &exit_code);
  ldvcal::cli::AddDemoCommand(app, &exit_code);
  ldvcal::cli::AddMonteCarloCommand(app, &exit_code);
  ldvcal::cli::AddValidateCommand(app, &exit_code);
  ldvcal::cli::AddTabulateCommand(app, &exit_code);
  ldvcal::cli::AddInspectCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints the help and exits 0; any other parse error is bad input: one line (SPEC §4),
    // not CLI11's two ("...\nRun with --help for more information.").
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "ldvcal: error: " << e.what() << " (see ldvcal --help)\n";
    return e.get_exit_code();
  } catch (const ldvcal::InputError& e) {
    std::cerr << "ldvcal: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "ldvcal: internal error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
