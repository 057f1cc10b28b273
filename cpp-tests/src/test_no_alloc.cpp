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

void gpc() {
  const double a[1] = {0.8}, b[2] = {0.15, 0.05};
  FhgpcGpc *g = nullptr;
  CHECK(fhgpc_gpc_new(a, 1, b, 2, 1, 10, 2, 0.1, &g) == FHGPC_STATUS_OK);
  const std::vector<double> specials = special_values();
  gpc_special_sweep(g, specials);  // warm-up
  long n = heap_calls_in([&] { gpc_special_sweep(g, specials); });
  CHECK(n == 0);
  if (n != 0) std::printf("GPC calls made %ld heap calls\n", n);
  fhgpc_gpc_free(g);
}

void blocks() {
  const double cores[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double d[5] = {0.0, 0.1, 0.3, 0.6, 1.0};
  FhgpcIdentifier *id = nullptr;
  FhgpcInverse *inv = nullptr;
  CHECK(fhgpc_identifier_new(1, 1, 1, cores, 5, 0.99, 100, &id) == FHGPC_STATUS_OK);
  CHECK(fhgpc_inverse_new(cores, d, 5, 0.7, &inv) == FHGPC_STATUS_OK);
  const std::vector<double> specials = special_values();
  long n = heap_calls_in([&] {
    identifier_special_sweep(id, specials);
    inverse_special_sweep(inv, specials);
  });
  CHECK(n == 0);
  if (n != 0) std::printf("identifier/inverse calls made %ld heap calls\n", n);
  fhgpc_identifier_free(id);
  fhgpc_inverse_free(inv);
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

// Every per-sample controller function, succeeding and failing in every
// way, after a warm-up that reaches every code path once.
void controller(const FhgpcConfig &cfg, const char *name) {
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  const std::vector<double> specials = special_values();
  Plant plant;
  int k = 0;
  auto sweep = [&] {
    double u = 0;
    for (int j = 0; j < 60; ++j, ++k) {
      (void)fhgpc_controller_step(c, setpoint_at(k), plant.y, &u);
      plant.step(u);
    }
    for (double v : specials) {
      (void)fhgpc_controller_step(c, setpoint_at(k), v, &u);
      (void)fhgpc_controller_step(c, v, plant.y, &u);
      (void)fhgpc_controller_set_applied_input(c, v);
      for (uint32_t mode : {0u, 1u, 2u, 5u}) {
        for (uint32_t q : {0u, 1u, 2u, 5u}) {
          FhgpcStepInput in;
          in.struct_size = sizeof in;
          (void)fhgpc_step_input_default(&in);
          in.mode = mode;
          in.y_quality = q;
          in.setpoint = setpoint_at(k);
          in.y = plant.y;
          in.u_applied = (mode == 0) ? v : 0.4;
          FhgpcStepOutput out;
          out.struct_size = sizeof out;
          (void)fhgpc_controller_step_ex(c, &in, &out);
          in.y = v;
          (void)fhgpc_controller_step_ex(c, &in, &out);
          out.struct_size = 3;
          (void)fhgpc_controller_step_ex(c, &in, &out);
        }
      }
    }
    // Back to AUTO and the loop, through a manual period.
    for (int j = 0; j < 20; ++j, ++k) {
      FhgpcStepInput in;
      in.struct_size = sizeof in;
      (void)fhgpc_step_input_default(&in);
      in.mode = j < 10 ? FHGPC_MODE_MANUAL : FHGPC_MODE_AUTO;
      in.u_applied = j < 10 ? 0.7 : qnan();
      in.setpoint = setpoint_at(k);
      in.y = plant.y;
      FhgpcStepOutput out;
      out.struct_size = sizeof out;
      (void)fhgpc_controller_step_ex(c, &in, &out);
      plant.step(out.u);
    }
    (void)fhgpc_controller_step(nullptr, 0.5, 0.5, &u);
    (void)fhgpc_controller_step(c, 0.5, 0.5, nullptr);
    FhgpcDiagnostics d;
    d.struct_size = sizeof d;
    (void)fhgpc_controller_diagnostics(c, &d);
    d.struct_size = 1;
    (void)fhgpc_controller_diagnostics(c, &d);
    double a[8], b[8], dd[64];
    (void)fhgpc_controller_model(c, a, 8, b, 8, dd, 64);
    (void)fhgpc_controller_model(c, a, 0, b, 8, dd, 64);
    char msg[128];
    (void)fhgpc_last_error_message(msg, sizeof msg);
  };
  sweep();  // warm-up (uncounted)
  const long n = heap_calls_in(sweep);
  CHECK(n == 0);
  if (n != 0) std::printf("%s: per-sample controller calls made %ld heap calls\n", name, n);
  fhgpc_controller_free(c);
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
  gpc();
  blocks();
  controller(small_config(), "plain");
  FhgpcConfig backlash = small_config();
  backlash.backlash = 0.05;
  controller(backlash, "backlash");
  FhgpcConfig limited = small_config();
  limited.y_min = 0.0;
  limited.y_max = 0.5;
  limited.dv_max = 0.05;
  limited.nd_max = 3;
  limited.ref_filter_pole = 0.7;
  limited.xi = 0.7;
  controller(limited, "limits+dead-time estimation");
  return finish("test_no_alloc");
}
