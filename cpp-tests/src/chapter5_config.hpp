// The FhgpcConfig of a chapter 5 scenario: the library's defaults with the
// scenario's plant limits, structure and GPC tuning. One definition for the
// closed-loop tests and the golden-vector generator, so the committed
// vectors come from the configuration the tests run.
#pragma once

#include <cstring>

#include "chapter5_plants.hpp"
#include "fhgpc.h"

namespace chapter5 {

inline FhgpcStatus scenario_config(const Scenario &s, FhgpcConfig *cfg) {
  std::memset(cfg, 0, sizeof *cfg);
  cfg->struct_size = sizeof *cfg;
  const FhgpcStatus st = fhgpc_config_default(cfg);
  cfg->sample_time = s.sample_time;
  cfg->n_sets = s.n_sets;
  cfg->u_min = s.u_min;
  cfg->u_max = s.u_max;
  cfg->u_init = s.u_init;
  cfg->dv_max = s.dv_max;
  cfg->na = s.na;
  cfg->nb = s.nb;
  cfg->nd = s.delay;
  cfg->hp = s.hp;
  cfg->hc = s.hc;
  cfg->lambda = s.lambda;
  cfg->xi = s.xi;
  cfg->backlash = s.backlash;
  return st;
}

}  // namespace chapter5
