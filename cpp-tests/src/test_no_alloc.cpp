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

void fuzzy() {
  const double cores[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[] = {0.0, 0.1, 0.3, 0.6, 1.0};
  FhgpcFuzzy *f = nullptr;
  CHECK(fhgpc_fuzzy_new(cores, d, 5, &f) == FHGPC_STATUS_OK);
  const std::vector<double> specials = special_values();  // allocated outside the count
  long n = heap_calls_in([&] {
    double x, mu[5], short_buf[2];
    size_t sets;
    for (double u : specials) {
      (void)fhgpc_fuzzy_eval(f, u, &x);
      (void)fhgpc_fuzzy_slope(f, u, &x);
      (void)fhgpc_fuzzy_memberships(f, u, mu, 5);
      (void)fhgpc_fuzzy_memberships(f, u, short_buf, 2);
    }
    (void)fhgpc_fuzzy_eval(nullptr, 0.5, &x);
    (void)fhgpc_fuzzy_eval(f, 0.5, nullptr);
    (void)fhgpc_fuzzy_n_sets(f, &sets);
    (void)fhgpc_fuzzy_set_consequents(f, d, 5);
    (void)fhgpc_fuzzy_set_consequents(f, d, 4);
    (void)fhgpc_fuzzy_consequents(f, mu, 5);
    (void)fhgpc_fuzzy_consequents(f, short_buf, 2);
    char msg[64];
    (void)fhgpc_last_error_message(msg, sizeof msg);
  });
  CHECK(n == 0);
  if (n != 0) std::printf("fuzzy per-sample calls made %ld heap calls\n", n);
  fhgpc_fuzzy_free(f);
}

void qp() {
  FhgpcQp *q = nullptr;
  FhgpcMiqp *mi = nullptr;
  CHECK(fhgpc_qp_new(2, 1, 0, &q) == FHGPC_STATUS_OK);
  CHECK(fhgpc_miqp_new(2, 1, 0, 0, &mi) == FHGPC_STATUS_OK);
  const std::vector<double> specials = special_values();
  long n = heap_calls_in([&] { qp_special_sweep(q, mi, specials); });
  CHECK(n == 0);
  if (n != 0) std::printf("QP/MIQP solves made %ld heap calls\n", n);
  fhgpc_qp_free(q);
  fhgpc_miqp_free(mi);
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

  fuzzy();
  qp();
  return finish("test_no_alloc");
}
