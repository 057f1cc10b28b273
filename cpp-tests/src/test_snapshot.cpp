// The lock-free diagnostics snapshot (docs/ABI.md, "Threads"): the thread
// that steps a controller publishes after each sample, two reader threads
// read all the while. Every read must be one whole publication: its sample
// count equals the number of publications (one publication per counted
// sample), the count never goes back, every value is finite; after the run
// the snapshot equals fhgpc_controller_diagnostics field by field. Also the
// edges: NULL pointers, a wrong struct size, nothing published yet.
#include <atomic>
#include <cstring>
#include <thread>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

namespace {

constexpr int kSamples = 3000;

FhgpcDiagnostics empty_diagnostics() {
  FhgpcDiagnostics d;
  std::memset(static_cast<void *>(&d), 0, sizeof d);
  d.struct_size = sizeof d;
  return d;
}

bool finite(const FhgpcDiagnostics &d) {
  return std::isfinite(d.w) && std::isfinite(d.v) && std::isfinite(d.dv) && std::isfinite(d.u) &&
         std::isfinite(d.y_pred) && std::isfinite(d.prediction_error);
}

void edges() {
  FhgpcSnapshot *snap = nullptr;
  CHECK(fhgpc_snapshot_new(nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_snapshot_new(&snap) == FHGPC_STATUS_OK && snap != nullptr);
  FhgpcDiagnostics d = empty_diagnostics();
  uint64_t n = 99;
  CHECK(fhgpc_snapshot_read(snap, &d, &n) == FHGPC_STATUS_OK);
  CHECK(n == 0 && d.steps == 0 && d.flags == 0 && d.w == 0.0);
  CHECK(fhgpc_snapshot_read(snap, &d, nullptr) == FHGPC_STATUS_OK);
  CHECK(fhgpc_snapshot_read(nullptr, &d, &n) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_snapshot_read(snap, nullptr, &n) == FHGPC_STATUS_NULL_POINTER);
  FhgpcDiagnostics wrong = poisoned_struct<FhgpcDiagnostics>(sizeof(FhgpcDiagnostics) - 8);
  const FhgpcDiagnostics before = wrong;
  CHECK(fhgpc_snapshot_read(snap, &wrong, &n) == FHGPC_STATUS_INVALID_INPUT);
  CHECK(same_bytes(wrong, before));
  CHECK(fhgpc_snapshot_publish(snap, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(fhgpc_snapshot_publish(nullptr, nullptr) == FHGPC_STATUS_NULL_POINTER);
  CHECK(std::strstr(fhgpc_status_str(FHGPC_STATUS_BUSY), "FHGPC_STATUS_BUSY") != nullptr);
  fhgpc_snapshot_free(snap);
  fhgpc_snapshot_free(nullptr);
}

void concurrent_readers() {
  const FhgpcConfig cfg = small_config();
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  FhgpcSnapshot *snap = nullptr;
  CHECK(fhgpc_snapshot_new(&snap) == FHGPC_STATUS_OK);
  std::atomic<bool> done{false};
  std::atomic<int> bad{0};
  std::vector<std::thread> readers;
  std::vector<long> reads(2, 0);
  for (int t = 0; t < 2; ++t) {
    readers.emplace_back([&, t] {
      uint64_t last = 0;
      while (!done.load(std::memory_order_relaxed)) {
        FhgpcDiagnostics d = empty_diagnostics();
        uint64_t n = 0;
        const FhgpcStatus s = fhgpc_snapshot_read(snap, &d, &n);
        if (s == FHGPC_STATUS_BUSY) continue;
        if (s != FHGPC_STATUS_OK || n < last || d.steps != n || !finite(d)) bad.fetch_add(1);
        last = n;
        ++reads[t];
      }
    });
  }
  Plant plant;
  for (int k = 0; k < kSamples; ++k) {
    double u = 0;
    const FhgpcStatus s = fhgpc_controller_step(c, setpoint_at(k), plant.y, &u);
    CHECK(s == FHGPC_STATUS_OK || s == FHGPC_STATUS_TIME_LIMIT || s == FHGPC_STATUS_NUMERICAL);
    CHECK(fhgpc_snapshot_publish(snap, c) == FHGPC_STATUS_OK);
    plant.step(u);
  }
  done.store(true);
  for (auto &r : readers) r.join();
  CHECK(bad.load() == 0);
  CHECK(reads[0] > 0 && reads[1] > 0);
  FhgpcDiagnostics got = empty_diagnostics(), want = empty_diagnostics();
  uint64_t n = 0;
  CHECK(fhgpc_snapshot_read(snap, &got, &n) == FHGPC_STATUS_OK);
  CHECK(fhgpc_controller_diagnostics(c, &want) == FHGPC_STATUS_OK);
  CHECK(n == static_cast<uint64_t>(kSamples) && want.steps == n);
  CHECK(got.steps == want.steps && got.w == want.w && got.v == want.v && got.dv == want.dv &&
        got.u == want.u && got.y_pred == want.y_pred &&
        got.prediction_error == want.prediction_error && got.nd_estimate == want.nd_estimate &&
        got.qp_iterations == want.qp_iterations && got.mip_nodes == want.mip_nodes &&
        got.flags == want.flags && got.oscillations == want.oscillations);
  fhgpc_snapshot_free(snap);
  fhgpc_controller_free(c);
}

}  // namespace

int main() {
  edges();
  concurrent_readers();
  return finish("test_snapshot");
}
