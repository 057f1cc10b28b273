// "After *_new succeeds, no function that runs once per sample allocates
// heap memory — even when it fails." Proven from outside: this program
// defines malloc, calloc, realloc, free and the aligned variants itself
// (they interpose on libc's for the whole process, libfhgpc included),
// forwarding to glibc's __libc_* entry points and counting every call made
// while counting is on. Built only in the plain configuration (ASan owns
// malloc in the sanitizer build).
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

extern "C" {
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void __libc_free(void *);
void *__libc_memalign(size_t, size_t);
}

namespace {
std::atomic<bool> counting{false};
std::atomic<long> heap_calls{0};
std::atomic<long> interposed{0};  // every call, counting or not: proves the interposition works

inline void note() {
  interposed.fetch_add(1, std::memory_order_relaxed);
  if (counting.load(std::memory_order_relaxed)) heap_calls.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void *malloc(size_t n) {
  note();
  return __libc_malloc(n);
}
void *calloc(size_t n, size_t m) {
  note();
  return __libc_calloc(n, m);
}
void *realloc(void *p, size_t n) {
  note();
  return __libc_realloc(p, n);
}
void free(void *p) {
  if (p != nullptr) note();
  __libc_free(p);
}
void *memalign(size_t a, size_t n) {
  note();
  return __libc_memalign(a, n);
}
void *aligned_alloc(size_t a, size_t n) {
  note();
  return __libc_memalign(a, n);
}
int posix_memalign(void **out, size_t a, size_t n) {
  note();
  void *p = __libc_memalign(a, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}

using namespace fhgpc_test;

namespace {

// Runs `body` with counting on and returns the heap calls it made.
template <class F>
long heap_calls_in(F body) {
  heap_calls.store(0);
  counting.store(true);
  body();
  counting.store(false);
  return heap_calls.load();
}

}  // namespace

int main() {
  // The interposition is live for the library: its constructors allocate.
  long before = interposed.load();
  FhgpcFuzzy *f = nullptr;
  const double cores[] = {0.0, 1.0};
  const double d[] = {0.0, 1.0};
  CHECK(fhgpc_fuzzy_new(cores, d, 2, &f) == FHGPC_STATUS_OK);
  CHECK(interposed.load() > before);
  fhgpc_fuzzy_free(f);

  // Each sweep is counted from its first call after the handle's *_new.
  size_t sweeps = 0;
  sweep_every_handle([&](const char *name, auto &body) {
    const long n = heap_calls_in(body);
    CHECK(n == 0);
    if (n != 0) std::printf("%s: per-sample calls made %ld heap calls\n", name, n);
    ++sweeps;
  });
  CHECK(sweeps == 4 + sweep_configs().size());  // fuzzy, QP/MIQP, GPC, identifier/inverse
  return finish("test_no_alloc");
}
