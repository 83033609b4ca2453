// The Catch2 main of every test executable: the same process set-up as the atlas program
// (core/process.h: allocator tuning and the OpenMP wait policy), then the tests.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "atlas/core/process.h"

int main(int argc, char** argv) {
  atlas::init_process(argv);
  return Catch::Session().run(argc, argv);
}
