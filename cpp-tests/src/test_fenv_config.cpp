// The floating-point-trap promise for construction: every double field of
// FhgpcConfig set to every special value (NaN, inf, huge, subnormal...), the
// controller built and, when the configuration is valid, run for 50
// samples, with FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW trapping. Each case
// runs in a child process, so one trap does not hide the others; every
// trapping case is named.
#include <fenv.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

#include "check.hpp"
#include "fhgpc.h"
#include "misuse_common.hpp"

using namespace fhgpc_test;

int main() {
  constexpr int kTraps = FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW;
  struct Field {
    const char *name;
    double FhgpcConfig::*member;
  };
  const Field fields[] = {{"sample_time", &FhgpcConfig::sample_time},
                          {"u_min", &FhgpcConfig::u_min},
                          {"u_max", &FhgpcConfig::u_max},
                          {"du_max", &FhgpcConfig::du_max},
                          {"forgetting", &FhgpcConfig::forgetting},
                          {"p0", &FhgpcConfig::p0},
                          {"lambda", &FhgpcConfig::lambda},
                          {"dv_max", &FhgpcConfig::dv_max},
                          {"y_min", &FhgpcConfig::y_min},
                          {"y_max", &FhgpcConfig::y_max},
                          {"xi", &FhgpcConfig::xi},
                          {"ref_filter_pole", &FhgpcConfig::ref_filter_pole},
                          {"backlash", &FhgpcConfig::backlash},
                          {"u_init", &FhgpcConfig::u_init}};
  int cases = 0;
  for (const Field &f : fields) {
    for (double v : special_values()) {
      ++cases;
      pid_t pid = fork();
      if (pid == 0) {
        FhgpcConfig w = small_config();
        w.*f.member = v;
        feenableexcept(kTraps);
        FhgpcController *c = nullptr;
        if (fhgpc_controller_new(&w, &c) == FHGPC_STATUS_OK) {
          Plant plant;
          double u = 0;
          for (int k = 0; k < 50; ++k) {
            (void)fhgpc_controller_step(c, setpoint_at(k), plant.y, &u);
            fedisableexcept(kTraps);  // the test's own plant may overflow
            plant.step(u);
            feenableexcept(kTraps);
          }
        }
        fhgpc_controller_free(c);
        _exit(0);
      }
      int status = 0;
      waitpid(pid, &status, 0);
      if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
        std::printf("trap or crash with %s = %g (signal %d)\n", f.name, v,
                    WIFSIGNALED(status) ? WTERMSIG(status) : 0);
        CHECK(false);
      }
    }
  }
  std::printf("%d configurations tried\n", cases);
  return finish("test_fenv_config");
}
