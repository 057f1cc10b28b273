// Replays the golden vectors (cpp-tests/golden/chapter5_system_c.csv, made by
// golden/golden_gen.cpp) through the library: the configuration from the
// file's "# config" line, every row's inputs into fhgpc_controller_step_ex,
// and its outputs compared: u to 1e-12, status, flags and fallback level
// exactly. Any wrapper or port can be checked against the same file.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "check.hpp"
#include "fhgpc.h"

#ifndef FHGPC_GOLDEN_CSV
#error "FHGPC_GOLDEN_CSV names the golden vector file"
#endif

using namespace fhgpc_test;

namespace {

// The "key=value" pairs of the "# config" line.
std::map<std::string, double> config_fields(const std::string &line) {
  std::map<std::string, double> kv;
  std::istringstream words(line.substr(std::strlen("# config ")));
  std::string w;
  while (words >> w) {
    const auto eq = w.find('=');
    if (eq != std::string::npos) kv[w.substr(0, eq)] = std::strtod(w.c_str() + eq + 1, nullptr);
  }
  return kv;
}

bool build_config(const std::map<std::string, double> &kv, FhgpcConfig &cfg) {
  cfg.struct_size = sizeof cfg;
  fhgpc_config_default(&cfg);
  struct F {
    const char *name;
    double *d;
    uint32_t *u;
  } fields[] = {{"sample_time", &cfg.sample_time, nullptr}, {"n_sets", nullptr, &cfg.n_sets},
                {"u_min", &cfg.u_min, nullptr},             {"u_max", &cfg.u_max, nullptr},
                {"du_max", &cfg.du_max, nullptr},           {"na", nullptr, &cfg.na},
                {"nb", nullptr, &cfg.nb},                   {"nd", nullptr, &cfg.nd},
                {"nd_max", nullptr, &cfg.nd_max},           {"forgetting", &cfg.forgetting, nullptr},
                {"p0", &cfg.p0, nullptr},                   {"hp", nullptr, &cfg.hp},
                {"hc", nullptr, &cfg.hc},                   {"lambda", &cfg.lambda, nullptr},
                {"dv_max", &cfg.dv_max, nullptr},           {"y_min", &cfg.y_min, nullptr},
                {"y_max", &cfg.y_max, nullptr},             {"xi", &cfg.xi, nullptr},
                {"ref_filter_pole", &cfg.ref_filter_pole, nullptr},
                {"backlash", &cfg.backlash, nullptr},       {"u_init", &cfg.u_init, nullptr}};
  for (const F &f : fields) {
    const auto it = kv.find(f.name);
    if (it == kv.end()) {
      std::printf("golden: the config line has no %s\n", f.name);
      return false;
    }
    if (f.d) *f.d = it->second;
    else *f.u = static_cast<uint32_t>(it->second);
  }
  return kv.size() == sizeof fields / sizeof fields[0];
}

}  // namespace

int main() {
  std::ifstream file(FHGPC_GOLDEN_CSV);
  CHECK(file.good());
  std::string line;
  FhgpcConfig cfg;
  bool have_config = false;
  while (std::getline(file, line) && line.rfind("#", 0) == 0)
    if (line.rfind("# config ", 0) == 0) have_config = build_config(config_fields(line), cfg);
  CHECK(have_config);
  CHECK(line == "k,r,y,quality,mode,u_applied,u,status,flags,fallback_level");
  FhgpcController *c = nullptr;
  CHECK(have_config && fhgpc_controller_new(&cfg, &c) == FHGPC_STATUS_OK);
  if (!c) return finish("test_golden");

  long rows = 0, u_off = 0, other_off = 0, events = 0;
  double worst = 0.0;
  while (std::getline(file, line)) {
    std::vector<std::string> col;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) col.push_back(cell);
    CHECK(col.size() == 10);
    if (col.size() != 10) break;
    CHECK(std::stol(col[0]) == rows);
    FhgpcStepInput in;
    in.struct_size = sizeof in;
    fhgpc_step_input_default(&in);
    in.setpoint = std::strtod(col[1].c_str(), nullptr);
    in.y = std::strtod(col[2].c_str(), nullptr);
    in.y_quality = static_cast<uint32_t>(std::stoul(col[3]));
    in.mode = static_cast<uint32_t>(std::stoul(col[4]));
    in.u_applied = std::strtod(col[5].c_str(), nullptr);
    events += in.y_quality != FHGPC_QUALITY_GOOD || in.mode != FHGPC_MODE_AUTO ||
              !std::isnan(in.u_applied);
    FhgpcStepOutput out;
    out.struct_size = sizeof out;
    fhgpc_step_output_default(&out);
    const FhgpcStatus st = fhgpc_controller_step_ex(c, &in, &out);
    const double err = std::fabs(out.u - std::strtod(col[6].c_str(), nullptr));
    worst = std::fmax(worst, err);
    if (!(err <= 1e-12)) ++u_off;
    if (st != std::stol(col[7]) || out.flags != std::stoul(col[8]) ||
        out.fallback_level != std::stoul(col[9]))
      ++other_off;
    ++rows;
  }
  std::printf("golden: %ld rows (%ld with quality/mode/applied-input events), max |du| %.3g, "
              "%ld u beyond 1e-12, %ld status/flags/fallback mismatches\n",
              rows, events, worst, u_off, other_off);
  CHECK(rows >= 1000);
  CHECK(events > 0);
  CHECK(u_off == 0);
  CHECK(other_off == 0);
  fhgpc_controller_free(c);
  return finish("test_golden");
}
