#include "atlas/core/process.h"

#include <unistd.h>

#include <cstdlib>

#include "atlas/core/allocator.h"

#if defined(ATLAS_WITH_OPENMP)
#include <omp.h>
#endif

namespace atlas {

void init_process(char** argv) {
  tune_allocator();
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
