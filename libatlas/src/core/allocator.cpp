#include "atlas/core/allocator.h"

#include <mutex>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace atlas {

void tune_allocator() {
  static std::once_flag once;
  std::call_once(once, [] {
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
  });
}

}  // namespace atlas
