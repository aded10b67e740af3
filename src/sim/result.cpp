// The run's result and its RESULT line (see include/juggler/sim/result.h).
#include "juggler/sim/result.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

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

namespace {

TimingSummary summarize_timing(const std::vector<ImpactOutcome>& impacts) {
  TimingSummary t;
  double time_us = 0.0;
  for (const ImpactOutcome& o : impacts) {
    const juggling::IntervalDecision& d = o.timing;
    if (!(d.interval > 0.0)) continue;  // no decision recorded for this impact
    if (t.decisions == 0) t.interval_min = t.interval_max = d.interval;
    ++t.decisions;
    t.chosen += d.chosen ? 1 : 0;
    t.fixed += d.chosen ? 0 : 1;
    t.checked += d.checked ? 1 : 0;
    t.unconverged += d.chosen && !d.converged ? 1 : 0;
    t.infeasible += d.status == juggling::IntervalStatus::kInfeasible ? 1 : 0;
    t.interval_min = std::min(t.interval_min, d.interval);
    t.interval_max = std::max(t.interval_max, d.interval);
    if (std::isfinite(d.desired)) t.tempo_deviation_max = std::max(t.tempo_deviation_max, std::abs(d.interval - d.desired));
    if (d.checked) t.joint_speed_ratio_max = std::max(t.joint_speed_ratio_max, d.joint_speed_ratio);
    time_us += d.time_us;
  }
  if (t.decisions > 0) t.time_us_mean = time_us / t.decisions;
  return t;
}

double binding_ratio(const juggling::IntervalDecision& d) {
  switch (d.binding) {
    case juggling::BindingLimit::kJointSpeed: return d.joint_speed_ratio;
    case juggling::BindingLimit::kJointAcceleration: return d.joint_accel_ratio;
    case juggling::BindingLimit::kPositionMargin: return d.position_margin;
    case juggling::BindingLimit::kPaddleSpeed: return d.paddle_speed;
    case juggling::BindingLimit::kPaddleAcceleration: return d.paddle_acceleration;
    case juggling::BindingLimit::kNone: break;
  }
  return 0.0;
}

void append(std::string& line, const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  line += buf;
}

}  // namespace

ResultDetail result_detail(const SimResult& r) {
  ResultDetail d;
  const bool all = !r.errors.empty() && static_cast<long>(r.errors.size()) == r.error_windows.count() + r.error_windows.non_finite();
  if (all) {
    std::vector<double> e;
    for (double x : r.errors)
      if (std::isfinite(x)) e.push_back(x);
    std::sort(e.begin(), e.end());
    d.p95_error = e.empty() ? 0.0 : ErrorWindows::sorted_quantile(e.data(), e.size(), 0.95);
  } else {
    d.p95_error = r.error_windows.quantile(0.95);
    d.p95_exact = r.error_windows.count() == 0;
  }
  d.identifying = r.identifying;
  d.identification = r.identification;
  d.timing = summarize_timing(r.impacts);
  for (const ImpactOutcome& o : r.impacts)
    if (o.timing.status == juggling::IntervalStatus::kInfeasible)
      d.binding.push_back({o.index, o.timing.binding, o.timing.binding_joint, binding_ratio(o.timing)});
  return d;
}

std::string result_detail_line(const std::string& name, const SimResult& r, const std::vector<std::string>& joint_names) {
  const ResultDetail d = result_detail(r);
  std::string line = "RESULT " + name + "_detail";
  append(line, " p95_error_mm=%.4f", 1e3 * d.p95_error);
  if (!d.identifying) {
    line += " identification=off";
  } else {
    const estimation::ModelEstimate& m = d.identification;
    const std::pair<const char*, const estimation::IdentifiedParameter*> params[] = {
        {"kd", &m.drag}, {"kl", &m.lift}, {"e", &m.restitution}, {"kp", &m.tangential}};
    line += " identification=on";
    std::string identified;
    for (const auto& p : params) {
      line += std::string(" ") + p.first;
      append(line, "=%.6g", p.second->value);
      line += std::string(" ") + p.first;
      append(line, "_sd=%.3g", p.second->sd);
      if (p.second->identified) identified += (identified.empty() ? "" : ",") + std::string(p.first);
    }
    line += " identified=" + (identified.empty() ? std::string("none") : identified);
    line += " model_updates=" + std::to_string(r.model_updates);
  }
  const TimingSummary& t = d.timing;
  line += " intervals=" + std::to_string(t.decisions) + " chosen=" + std::to_string(t.chosen) +
          " fixed=" + std::to_string(t.fixed) + " checked=" + std::to_string(t.checked) +
          " unconverged=" + std::to_string(t.unconverged);
  append(line, " interval_min_s=%.4f", t.interval_min);
  append(line, " interval_max_s=%.4f", t.interval_max);
  append(line, " tempo_dev_max_ms=%.3f", 1e3 * t.tempo_deviation_max);
  append(line, " joint_speed_ratio_max=%.3f", t.joint_speed_ratio_max);
  line += " timing_infeasible=" + std::to_string(t.infeasible) + " binding_joints=";
  if (d.binding.empty()) line += "none";
  const std::size_t shown = std::min<std::size_t>(d.binding.size(), kDetailBindingShown);
  for (std::size_t i = 0; i < shown; ++i) {
    const BindingJoint& b = d.binding[i];
    if (i) line += ",";
    line += std::to_string(b.impact) + ":";
    if (b.joint >= 0 && static_cast<std::size_t>(b.joint) < joint_names.size())
      line += joint_names[static_cast<std::size_t>(b.joint)];
    else
      line += b.joint >= 0 ? "joint" + std::to_string(b.joint) : std::string("paddle");
    line += std::string(":") + juggling::to_string(b.limit);
    append(line, ":%.3f", b.ratio);
  }
  if (shown < d.binding.size()) line += ",+" + std::to_string(d.binding.size() - shown) + "_more";
  return line;
}

}  // namespace juggler::sim
