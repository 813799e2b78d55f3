#pragma once
// ptp::sc_run(...): sc_core::sc_start(...), then (AddressSanitizer builds only) tells ASan again
// where the calling thread's stack is. Every sc_start of ptp goes through it.
//
// Why: Debian's SystemC 2.3.4 announces its QuickThreads coroutine switches to ASan
// (__sanitizer_start_switch_fiber) with the target coroutine's stack bounds, but the main
// coroutine (the thread that called sc_start) has no stack of SystemC's own: its bounds are
// (nullptr, 0). After the first switch back from a SystemC thread, ASan therefore believes the
// main thread's stack is [0, 0). A C++ exception thrown later on that stack (an option refused
// after an earlier simulation, e.g. tests/test_bus_timing.cpp) makes __asan_handle_no_return
// print "ignoring requested __asan_handle_no_return: stack type: default top: 0x000000000000" and
// leave the unwound frames' redzones poisoned; the next throw's own sigaltstack call then reports
// a stack-buffer-overflow that is not there (docs/robustness.md has the reproduction). SystemC
// 3.0.1 fixed its annotation (accellera-official/systemc 1a61764c1 records the bounds of the
// stack it switches away from); until Debian ships it, this restores the bounds after each
// sc_start. The bounds are the thread's real stack (pthread_getattr_np), read once per thread.
#include <utility>

#include <systemc>

#if defined(__SANITIZE_ADDRESS__)
#define PTP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PTP_ASAN 1
#endif
#endif

#ifdef PTP_ASAN
#include <pthread.h>
#include <sanitizer/common_interface_defs.h>
#endif

namespace ptp {

// Re-announces the calling thread's own stack to ASan (a no-op without ASan).
inline void sc_asan_restore_stack() {
#ifdef PTP_ASAN
  struct Bounds {
    void* bottom = nullptr;
    size_t size = 0;
    Bounds() {
      pthread_attr_t a;
      if (pthread_getattr_np(pthread_self(), &a) != 0) return;
      if (pthread_attr_getstack(&a, &bottom, &size) != 0) bottom = nullptr, size = 0;
      pthread_attr_destroy(&a);
    }
  };
  thread_local const Bounds b;
  if (!b.bottom) return;
  void* fake = nullptr;  // keeps the fake stack (detect_stack_use_after_return=1) of this thread
  __sanitizer_start_switch_fiber(&fake, b.bottom, b.size);
  __sanitizer_finish_switch_fiber(fake, nullptr, nullptr);
#endif
}

template <class... A>
void sc_run(A&&... a) {
  sc_core::sc_start(std::forward<A>(a)...);
  sc_asan_restore_stack();
}

}  // namespace ptp
