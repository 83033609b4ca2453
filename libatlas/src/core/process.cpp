#include "atlas/core/process.h"

#include <unistd.h>

#include <csignal>
#include <cstdlib>

#include "atlas/core/allocator.h"

#if defined(ATLAS_WITH_OPENMP)
#include <omp.h>
#endif

namespace atlas {

void init_process(char** argv) {
  tune_allocator();
  // a write past the file-size limit (ulimit -f) then fails with EFBIG, which the atlas writer
  // reports ("cannot commit: file size limit exceeded", nothing changed), instead of the signal
  // killing the process without a word in the middle of a commit; a handler already set is kept
  struct sigaction old {};
  if (::sigaction(SIGXFSZ, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) std::signal(SIGXFSZ, SIG_IGN);
#if defined(ATLAS_WITH_OPENMP)
  if (!argv || !argv[0]) return;
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT") || std::getenv("ATLAS_KEEP_OPENMP_WAIT")) return;
  if (omp_get_max_threads() <= 1) return;  // one thread never waits for another
  if (::setenv("GOMP_SPINCOUNT", "300", 0) != 0) return;
  ::execv("/proc/self/exe", argv);
  // the exec failed: carry on with the policy the runtime already read
#else
  (void)argv;
#endif
}

}  // namespace atlas
