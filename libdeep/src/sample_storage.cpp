// DeepImage's array storage (deep_image.h): huge-page backed when large.
#include <deep/deep_image.h>

#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace deep::detail {

void* allocateSampleStorage(std::size_t bytes) {
    void* p = nullptr;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    if (bytes >= 2 * kHuge && bytes <= std::size_t(-1) - kHuge) {
        const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
        p = std::aligned_alloc(kHuge, rounded);
        if (p) madvise(p, rounded, MADV_HUGEPAGE);
    }
#endif
    if (!p) p = std::malloc(bytes ? bytes : 1);
    if (!p) throw std::bad_alloc();
    return p;
}

void freeSampleStorage(void* p) noexcept {
    std::free(p);
}

} // namespace deep::detail
