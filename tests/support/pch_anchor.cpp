// Compiled with the tests' precompiled header (tests/CMakeLists.txt), so that the header exists for
// the test executables to reuse; the test main itself cannot use it.
