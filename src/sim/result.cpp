// The run's result and its RESULT line (see include/juggler/sim/result.h).
#include "juggler/sim/result.h"

#include <cstdio>

#include "juggler/core/validate.h"

namespace juggler::sim {

void Envelope::validate() const {
  const Validator v("Envelope");
  v.positive("tracking_error", tracking_error, "a bound > 0 m");
  v.positive("timing_error", timing_error, "a bound > 0 s");
  v.positive("target_error", target_error, "a bound > 0 m");
}

std::string result_line(const std::string& name, const SimResult& r) {
  char buf[512];
  const EnvelopeCounts& c = r.counts;
  std::snprintf(buf, sizeof buf,
                "RESULT %s impacts=%d mean_error_mm=%.4f max_error_mm=%.4f drops=%d status=%s tracking_steps=%ld "
                "limited_steps=%ld timing_impacts=%d wrong_paddle=%d target_impacts=%d degraded_plans=%d "
                "max_tracking_mm=%.4f infeasible_plans=%d",
                name.c_str(), r.impact_count, 1e3 * r.mean_error, 1e3 * r.max_error, r.drops, to_string(r.status),
                c.tracking_steps, c.limited_steps, c.timing_impacts, c.wrong_paddle, c.target_impacts,
                c.degraded_plans, 1e3 * r.max_tracking_error, c.infeasible_plans);
  return buf;
}

int preview_inaccurate_plans(const SimResult& r) {
  int n = 0;
  for (const ImpactOutcome& o : r.impacts)
    if (o.timing.checked && !o.timing.preview_accurate) ++n;
  return n;
}

}  // namespace juggler::sim
