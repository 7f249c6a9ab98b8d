// The amfce command line with example_pd registered in it: every command of `amfce` (run,
// compare, montecarlo, faults, params, list, ...) and `--controller example_pd`.
#include <amfce/cli.hpp>

int main(int argc, char** argv) { return amfce::cliMain(argc, argv); }
