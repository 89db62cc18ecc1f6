#include "client/cli/command.h"

int main(int argc, char** argv) { return weft::cli::Dispatch(argc, argv); }
