// The amfce command line as a function: `amfce::cliMain(argc, argv)` parses and runs one command
// exactly as the `amfce` program does (same sub-commands, options, messages and exit codes:
// 0 success, 1 the mission failed, 2 bad input, 3 render unavailable, 4 the results could not be
// written, 130 / 143 interrupted).
//
// A program that registers its own controllers (control/controller_registry.hpp) and calls this
// from its main is the `amfce` command line with those controllers in it:
//
//   #include <amfce/cli.hpp>
//   AMFCE_REGISTER_CONTROLLER(my_pd, {...});
//   int main(int argc, char** argv) { return amfce::cliMain(argc, argv); }
//
// Link `amfce::cli` (docs/api.md, "Your own controller").
#pragma once

namespace amfce {

/// Runs one amfce command; returns the process exit code. Writes to stdout, stderr and the
/// result directories the command names. Never throws.
int cliMain(int argc, char** argv);

}  // namespace amfce
