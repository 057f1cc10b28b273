// Thread safety as the header states it: a handle is used by one thread at a
// time, and different handles in different threads are independent. Eight
// closed loops (different set-point levels, one with backlash, one with
// output limits) run first one after the other, then all at once in eight
// threads, repeatedly; every sample's u must be bit-identical. Errors on one
// thread (a NaN measurement, a bad config) must not leak into another's
// last-error message.
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

namespace {

constexpr int kLoops = 8;
constexpr int kSamples = 400;

FhgpcConfig config_of(int i) {
  FhgpcConfig cfg = small_config();
  if (i % 4 == 1) cfg.backlash = 0.04;
  if (i % 4 == 2) {
    cfg.y_max = 0.5;
    cfg.dv_max = 0.05;
  }
  if (i % 4 == 3) cfg.nd_max = 3;
  return cfg;
}

// One loop's whole trajectory of u, also exercising the other per-sample
// calls and a rejected measurement along the way.
std::vector<double> trajectory(int i) {
  const FhgpcConfig cfg = config_of(i);
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  Plant plant;
  std::vector<double> us;
  us.reserve(kSamples);
  const double level = 0.1 + 0.05 * i;
  for (int k = 0; k < kSamples; ++k) {
    const double r = setpoint_at(k) * 0.5 + level;
    double u = 0;
    FhgpcStatus s = fhgpc_controller_step(c, r, plant.y, &u);
    CHECK(s == FHGPC_STATUS_OK || s == FHGPC_STATUS_TIME_LIMIT || s == FHGPC_STATUS_NUMERICAL);
    us.push_back(u);
    plant.step(u);
    if (k % 97 == 13) {
      double held = 0;
      CHECK(fhgpc_controller_step(c, r, qnan(), &held) == FHGPC_STATUS_INVALID_INPUT);
      CHECK(held == u);
      FhgpcDiagnostics d;
      d.struct_size = sizeof d;
      CHECK(fhgpc_controller_diagnostics(c, &d) == FHGPC_STATUS_OK);
    }
  }
  fhgpc_controller_free(c);
  return us;
}

}  // namespace

int main() {
  std::vector<std::vector<double>> sequential;
  for (int i = 0; i < kLoops; ++i) sequential.push_back(trajectory(i));

  for (int round = 0; round < 3; ++round) {
    std::vector<std::vector<double>> concurrent(kLoops);
    std::atomic<int> ready{0};
    std::vector<std::thread> threads;
    for (int i = 0; i < kLoops; ++i) {
      threads.emplace_back([&, i] {
        ready.fetch_add(1);
        while (ready.load() < kLoops) std::this_thread::yield();  // start together
        concurrent[i] = trajectory(i);
      });
    }
    for (auto &t : threads) t.join();
    for (int i = 0; i < kLoops; ++i) CHECK(concurrent[i] == sequential[i]);
  }

  // The last-error message is per thread: a failure on another thread does
  // not change this thread's message.
  FhgpcConfig bad = small_config();
  bad.hp = 0;
  FhgpcController *c = nullptr;
  CHECK(fhgpc_controller_new(&bad, &c) == FHGPC_STATUS_INVALID_CONFIG);
  const std::string mine = last_error();
  CHECK(mine.find("hp") != std::string::npos);
  std::string theirs;
  std::thread other([&] {
    theirs = last_error();  // nothing failed on this thread yet
    FhgpcConfig b2 = small_config();
    b2.lambda = -1;
    FhgpcController *c2 = nullptr;
    CHECK(fhgpc_controller_new(&b2, &c2) == FHGPC_STATUS_INVALID_CONFIG);
    CHECK(last_error().find("lambda") != std::string::npos);
  });
  other.join();
  CHECK(theirs.empty());
  CHECK(last_error() == mine);
  return finish("test_threads");
}
