// The `amfce` program: the command line of amfce::cliMain (apps/cli.cpp) and nothing else.
#include "amfce/cli.hpp"

int main(int argc, char** argv) { return amfce::cliMain(argc, argv); }
