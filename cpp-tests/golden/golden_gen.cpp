// Writes the golden vectors of one chapter 5 run through the C library
// (system_c of chapter5_plants.hpp, the first 2400 samples) to stdout:
//
//   cpp-tests/golden/golden_gen > cpp-tests/golden/chapter5_system_c.csv
//
// Besides the set-point pulses the run carries the events an integration
// meets: MANUAL at the start, BAD and UNCERTAIN stretches of the measurement,
// a TRACK stretch and an override of the applied input in AUTO. The lines
// starting with '#' give the configuration (every FhgpcConfig field, so a
// port can rebuild it) and the columns; test_golden replays the file.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>

#include "../src/chapter5_config.hpp"
#include "fhgpc.h"

namespace {

struct Event {
  uint32_t quality, mode;
  double u_applied;  // NaN: as commanded
};

// The events of sample k.
Event event_at(std::size_t k) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (k < 60) return {FHGPC_QUALITY_GOOD, FHGPC_MODE_MANUAL, 0.3};
  if (k >= 900 && k < 912) return {FHGPC_QUALITY_BAD, FHGPC_MODE_AUTO, nan};
  if (k >= 1500 && k < 1504) return {FHGPC_QUALITY_UNCERTAIN, FHGPC_MODE_AUTO, nan};
  if (k >= 2000 && k < 2040) return {FHGPC_QUALITY_GOOD, FHGPC_MODE_TRACK, 0.5};
  if (k >= 2200 && k < 2205) return {FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, 0.9};
  return {FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, nan};
}

}  // namespace

int main() {
  const chapter5::Scenario s = chapter5::scenario("system_c");
  const std::size_t n = 2400;
  FhgpcConfig cfg;
  if (chapter5::scenario_config(s, &cfg) != FHGPC_STATUS_OK) return 1;
  FhgpcController *c = nullptr;
  if (fhgpc_controller_new(&cfg, &c) != FHGPC_STATUS_OK) return 1;

  std::printf("# fhgpc golden vectors: chapter 5 system_c, %zu samples, libfhgpc %s\n", n,
              fhgpc_version());
  std::printf("# config sample_time=%.17g n_sets=%u u_min=%.17g u_max=%.17g du_max=%.17g "
              "na=%u nb=%u nd=%u nd_max=%u forgetting=%.17g p0=%.17g hp=%u hc=%u "
              "lambda=%.17g dv_max=%.17g y_min=%.17g y_max=%.17g xi=%.17g "
              "ref_filter_pole=%.17g backlash=%.17g u_init=%.17g\n",
              cfg.sample_time, cfg.n_sets, cfg.u_min, cfg.u_max, cfg.du_max, cfg.na, cfg.nb,
              cfg.nd, cfg.nd_max, cfg.forgetting, cfg.p0, cfg.hp, cfg.hc, cfg.lambda,
              cfg.dv_max, cfg.y_min, cfg.y_max, cfg.xi, cfg.ref_filter_pole, cfg.backlash,
              cfg.u_init);
  std::printf("# tuning: the defaults of fhgpc_tuning_default\n");
  std::printf("k,r,y,quality,mode,u_applied,u,status,flags,fallback_level\n");
  chapter5::Plant plant(s);
  for (std::size_t k = 0; k < n; ++k) {
    const Event e = event_at(k);
    FhgpcStepInput in;
    in.struct_size = sizeof in;
    fhgpc_step_input_default(&in);
    in.setpoint = s.reference.at(k * s.sample_time);
    in.y = plant.y();
    in.y_quality = e.quality;
    in.mode = e.mode;
    in.u_applied = e.u_applied;
    FhgpcStepOutput out;
    out.struct_size = sizeof out;
    fhgpc_step_output_default(&out);
    const FhgpcStatus st = fhgpc_controller_step_ex(c, &in, &out);
    std::printf("%zu,%.17g,%.17g,%" PRIu32 ",%" PRIu32 ",%.17g,%.17g,%" PRId32 ",%" PRIu32
                ",%" PRIu32 "\n",
                k, in.setpoint, in.y, in.y_quality, in.mode, in.u_applied, out.u, st, out.flags,
                out.fallback_level);
    // The plant gets what was applied: the override or the command.
    plant.step(std::isnan(e.u_applied) ? out.u : e.u_applied);
  }
  fhgpc_controller_free(c);
  return 0;
}
