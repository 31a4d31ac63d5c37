#include "heap_policy.h"

#include <utility>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace deeptools {

void mapLargeBlocksAlone() {
#if defined(__GLIBC__)
    // A fixed threshold also stops glibc's dynamic raise of it (and of the trim threshold).
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
#endif
}

deep::ProgressCallback trimmingHeap(deep::ProgressCallback progress) {
    return [progress = std::move(progress)](std::size_t done, std::size_t total) {
#if defined(__GLIBC__)
        malloc_trim(0);
#endif
        return progress ? progress(done, total) : true;
    };
}

} // namespace deeptools
