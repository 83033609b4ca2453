#pragma once
/// Process-wide set-up for programs built on libatlas, called first thing in main().
///
/// OpenMP waiting. libatlas parallelises many short loops (tenths of a millisecond each). With
/// GNU OpenMP's default policy idle threads spin for ~0.3 ms between loops, so on a machine
/// whose cores are busy with other processes a spinning thread holds a core while its partner
/// waits to be scheduled, and 2 threads ran up to 10x slower than 1. Passive waiting fixes that
/// but costs ~30% when the machine is idle. A short spin (GOMP_SPINCOUNT=300, a few microseconds)
/// keeps both: measured on 2 cores (docs/threads.md), `atlas register` on 2 threads takes
/// 0.73x its 1-thread time when idle and 1.03x with both cores busy (default policy: 1.7x).
/// libgomp reads its environment when the program loads, before main() runs, so
/// init_process() re-executes the program once (same pid, arguments and environment plus
/// GOMP_SPINCOUNT=300; about 20 ms) unless OMP_WAIT_POLICY or GOMP_SPINCOUNT is set already (a
/// user's own setting always wins), OpenMP runs one thread only, or ATLAS_KEEP_OPENMP_WAIT is set.
/// Without /proc/self/exe (or if the exec fails) the program goes on with the default policy.
///
/// Also calls tune_allocator() (core/allocator.h), and ignores SIGXFSZ unless a handler is set
/// already: a write past the file-size limit (ulimit -f) then fails with EFBIG, which the atlas
/// writer reports as one error with nothing changed, instead of the signal killing the program
/// mid-commit. Safe to call more than once.
namespace atlas {

/// @param argv  main()'s argv (null-terminated), used unchanged for the re-execution
void init_process(char** argv);

}  // namespace atlas
