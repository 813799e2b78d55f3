// The ptp binary's operator new: every allocation of 2 MiB or more is advised onto transparent
// huge pages (madvise MADV_HUGEPAGE; docs/stream.md "Its speed"). Such buffers are mapped afresh
// (tb/main.cpp's M_MMAP_THRESHOLD), and a fresh 4 KiB page costs a fault: `ptp prepare` of the
// bunny at 1024x768 touched 465k of them, a third of its CPU seconds in the kernel, and the
// 4 KiB pages' TLB misses cost as much again in user time. With the advice it takes 31k faults
// and half the CPU seconds, at the same peak RSS (each block's tail past its last whole huge page
// stays on 4 KiB pages). Where the system's THP mode is `never` the advice is ignored; under
// `always` it changes nothing. Memory is still malloc's: delete frees it.
#include <cstdint>
#include <cstdlib>
#include <new>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace {

void* allocate(std::size_t n) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t huge = std::size_t(2) << 20;
  if (n >= huge && n <= SIZE_MAX - huge) {
    // Aligned to 2 MiB, so that every whole 2 MiB extent of the block can be a huge page; the
    // tail past the last one stays on 4 KiB pages (a whole huge page there would cost up to 2 MiB
    // of resident memory per buffer that the buffer does not use).
    void* p = nullptr;
    if (posix_memalign(&p, huge, n) != 0) throw std::bad_alloc();
    madvise(p, n & ~(huge - 1), MADV_HUGEPAGE);  // (advice: a failure costs nothing)
    return p;
  }
#endif
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}

}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
