// The outgoing interval as a decision variable (see include/juggler/juggling/interval_choice.h,
// docs/timing.md).
#include "juggler/juggling/interval_choice.h"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "juggler/core/validate.h"

namespace juggler::juggling {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr unsigned kConstraints = 5;  // joint speed, joint acceleration, position margin, paddle speed, acceleration
}  // namespace

const char* to_string(IntervalCost c) {
  switch (c) {
    case IntervalCost::kPaddleAcceleration: return "paddle_acceleration";
    case IntervalCost::kJointSpeed: return "joint_speed";
    case IntervalCost::kPositionMargin: return "position_margin";
    case IntervalCost::kTempo: return "tempo";
    case IntervalCost::kWeighted: return "weighted";
  }
  return "unknown";
}

void IntervalChoiceOptions::validate() const {
  const Validator v("IntervalChoiceOptions");
  v.require(static_cast<int>(cost) >= 0 && static_cast<int>(cost) <= 4, "cost", static_cast<int>(cost),
            "paddle_acceleration, joint_speed, position_margin, tempo or weighted");
  for (const auto& [name, w] : {std::pair{"weight_acceleration", weight_acceleration},
                                std::pair{"weight_speed", weight_speed}, std::pair{"weight_margin", weight_margin},
                                std::pair{"weight_tempo", weight_tempo}})
    v.non_negative(name, w, "a weight >= 0");
  if (cost == IntervalCost::kWeighted)
    v.require(weight_acceleration + weight_speed + weight_margin + weight_tempo > 0.0, "weight_speed", weight_speed,
              "at least one weight > 0 with the weighted cost");
  v.positive("acceleration_scale", acceleration_scale, "a scale > 0 m/s^2");
  v.positive("tempo_scale", tempo_scale, "a scale > 0 s");
  v.require(std::isfinite(speed_fraction) && speed_fraction > 0.0 && speed_fraction <= 10.0, "speed_fraction",
            speed_fraction, "a fraction in (0, 10] of the joint velocity limits");
  v.require(std::isfinite(acceleration_fraction) && acceleration_fraction > 0.0 && acceleration_fraction <= 10.0,
            "acceleration_fraction", acceleration_fraction, "a fraction in (0, 10] of the acceleration limits");
  v.require(std::isfinite(min_position_margin) && min_position_margin >= 0.0 && min_position_margin < 0.5,
            "min_position_margin", min_position_margin, "a fraction of the joint range in [0, 0.5)");
  v.require(max_paddle_speed > 0.0, "max_paddle_speed", max_paddle_speed, "a speed > 0 m/s (inf: none)");
  v.require(max_paddle_acceleration > 0.0, "max_paddle_acceleration", max_paddle_acceleration,
            "an acceleration > 0 m/s^2 (inf: none)");
  v.require(max_evaluations >= 1 && max_evaluations <= 200, "max_evaluations", max_evaluations,
            "an integer in [1, 200] (inner evaluations per choice)");
  v.require(scan >= 1 && scan <= max_evaluations, "scan", scan, "an integer in [1, max_evaluations]");
  v.require(std::isfinite(tolerance) && tolerance >= 1e-6 && tolerance <= 0.1, "tolerance", tolerance,
            "an interval tolerance in [1e-6, 0.1] s");
}

struct IntervalChooser::Impl {
  IntervalChoiceOptions options;
  nlopt_opt opt = nullptr;
  // One choice's state (no allocation: plain members).
  IntervalChooser::Evaluate f = nullptr;
  void* user = nullptr;
  const IntervalChooser* self = nullptr;
  double lo = 0.0, hi = 0.0, desired = 0.0;
  int evaluations = 0, budget = 0;
  double last_x = std::numeric_limits<double>::quiet_NaN();    // the caller's last evaluation
  double cached_x = std::numeric_limits<double>::quiet_NaN();  // the point of last_cost, last_c
  CandidateFigures last;
  double last_cost = 0.0;
  double last_c[kConstraints] = {};
  // The best within the limits, and the least violating.
  bool have_feasible = false, have_usable = false;
  double best_x = 0.0, best_cost = kInf;
  double least_x = 0.0, least_violation = kInf, least_cost = kInf;
  CandidateFigures best, least;

  /// The constraints the choice holds (the fractions of the limits: a safety margin) or,
  /// `hard`, the limits themselves (speed and acceleration ratios 1, position margin 0):
  /// a plan is infeasible (IntervalStatus::kInfeasible) only beyond these.
  void constraints(const CandidateFigures& c, double* out, bool hard = false) const {
    IntervalChoiceOptions o = options;
    if (hard) {
      o.speed_fraction = o.acceleration_fraction = 1.0;
      o.min_position_margin = 0.0;
    }
    if (!c.usable) {
      for (unsigned i = 0; i < kConstraints; ++i) out[i] = 10.0;
      return;
    }
    const double penalty = (c.lookahead_failed ? 1.0 : 0.0) +
                           (c.checked && !usable(c.check_status) ? 1.0 : 0.0);
    const juggling::MotionFigures& m = c.motion;
    out[0] = c.checked ? m.joint_speed_ratio - o.speed_fraction : -1.0;
    out[1] = c.checked ? m.joint_accel_ratio - o.acceleration_fraction : -1.0;
    out[2] = c.checked && std::isfinite(m.position_margin) ? 10.0 * (o.min_position_margin - m.position_margin) : -1.0;
    out[3] = std::isfinite(o.max_paddle_speed) ? (c.paddle_speed - o.max_paddle_speed) / o.max_paddle_speed : -1.0;
    out[4] = std::isfinite(o.max_paddle_acceleration)
                 ? (c.paddle_acceleration - o.max_paddle_acceleration) / o.max_paddle_acceleration
                 : -1.0;
    for (unsigned i = 0; i < kConstraints; ++i) {
      if (!std::isfinite(out[i])) out[i] = 10.0;
      out[i] += penalty;
    }
  }

  /// Evaluates x (once: NLopt asks the objective and the constraints at the same point).
  void evaluate(double x) {
    x = std::clamp(x, lo, hi);
    if (x == cached_x) return;
    const CandidateFigures* known = have_feasible && x == best_x ? &best : have_usable && x == least_x ? &least : nullptr;
    if (known) {  // a point seen before (NLopt starts at the best one)
      cached_x = x;
      last_cost = self->cost(x, desired, *known);
      constraints(*known, last_c);
      return;
    }
    if (evaluations >= budget) return;  // the budget is spent: keep the last figures
    last = CandidateFigures();
    if (!f(user, x, last)) last.usable = false;
    ++evaluations;
    last_x = cached_x = x;
    last_cost = last.usable ? self->cost(x, desired, last) : 1e6;
    constraints(last, last_c);
    double v = -kInf;
    for (double c : last_c) v = std::max(v, c);
    if (last.usable) {
      have_usable = true;
      if (v <= 0.0 && last_cost < best_cost) {
        have_feasible = true;
        best_cost = last_cost;
        best_x = x;
        best = last;
      }
      if (v < least_violation || (v == least_violation && last_cost < least_cost)) {
        least_violation = v;
        least_cost = last_cost;
        least_x = x;
        least = last;
      }
    }
  }

  static double objective(unsigned, const double* x, double*, void* data) {
    Impl* me = static_cast<Impl*>(data);
    me->evaluate(x[0]);
    return me->last_cost;
  }
  static void mconstraint(unsigned m, double* result, unsigned, const double* x, double*, void* data) {
    Impl* me = static_cast<Impl*>(data);
    me->evaluate(x[0]);
    for (unsigned i = 0; i < m && i < kConstraints; ++i) result[i] = me->last_c[i];
  }

  void start(double lo_, double hi_, double desired_, IntervalChooser::Evaluate f_, void* user_, int budget_) {
    lo = lo_;
    hi = hi_;
    desired = desired_;
    f = f_;
    user = user_;
    evaluations = 0;
    budget = budget_;
    last_x = cached_x = std::numeric_limits<double>::quiet_NaN();
    have_feasible = have_usable = false;
    best_cost = least_violation = least_cost = kInf;
  }

  void finish(IntervalDecision& d, bool chosen) {
    const bool feasible = have_feasible;
    const double x = feasible ? best_x : least_x;
    if (!have_usable) {
      d.status = IntervalStatus::kNoPlan;
      d.interval = last_x;
      return;
    }
    // The caller's candidate must be the chosen one: evaluate it again if it was not last.
    if (x != last_x) {
      ++budget;  // the final evaluation is outside the search's budget
      last = CandidateFigures();
      const bool f_ok = f(user, x, last);
      (void)f_ok;  // the same interval as before: the same figures
      ++evaluations;
      last_x = cached_x = x;
      constraints(feasible ? best : least, last_c);
    }
    const CandidateFigures& c = feasible ? best : least;
    // Beyond the choice's margin is not beyond the robot's limits: infeasible only when
    // the chosen plan breaks the limits themselves.
    double hard[kConstraints];
    constraints(c, hard, true);
    double hv = -kInf;
    for (double h : hard) hv = std::max(hv, h);
    d.status = feasible || hv <= 0.0 ? IntervalStatus::kOk : IntervalStatus::kInfeasible;
    // The limit nearest to binding: the largest hard constraint (the first on ties).
    int bind = 0;
    for (int i = 1; i < static_cast<int>(kConstraints); ++i)
      if (hard[i] > hard[bind]) bind = i;
    d.binding = static_cast<BindingLimit>(bind + 1);
    d.binding_joint = bind == 0 ? c.motion.speed_joint : bind == 1 ? c.motion.accel_joint
                                                       : bind == 2 ? c.motion.margin_joint : -1;
    d.chosen = chosen;
    d.interval = x;
    d.cost = feasible ? best_cost : least_cost;
    double v = -kInf;
    for (double cv : last_c) v = std::max(v, cv);
    d.violation = v;
    d.checked = c.checked;
    d.joint_speed_ratio = c.motion.joint_speed_ratio;
    d.joint_accel_ratio = c.motion.joint_accel_ratio;
    d.position_margin = c.motion.position_margin;
    d.speed_joint = c.motion.speed_joint;
    d.margin_joint = c.motion.margin_joint;
    d.preview_accuracy = c.checked ? c.motion.accuracy : 0.0;
    d.preview_accurate = !c.checked || c.motion.accurate;
    d.accel_joint = c.motion.accel_joint;
    d.paddle_speed = c.paddle_speed;
    d.paddle_acceleration = c.paddle_acceleration;
  }
};

IntervalChooser::IntervalChooser(const IntervalChoiceOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  impl_->options = options;
  impl_->self = this;
  nlopt_opt o = nlopt_create(NLOPT_LN_COBYLA, 1);
  if (!o) throw std::runtime_error("IntervalChooser: NLopt could not create a COBYLA problem");
  impl_->opt = o;
  const double tol[kConstraints] = {1e-9, 1e-9, 1e-9, 1e-9, 1e-9};
  double lb = 0.0, ub = 1.0, step = 0.1;
  // Set once here: NLopt allocates these arrays the first time they are set.
  if (nlopt_set_min_objective(o, &Impl::objective, impl_.get()) < 0 ||
      nlopt_add_inequality_mconstraint(o, kConstraints, &Impl::mconstraint, impl_.get(), tol) < 0 ||
      nlopt_set_lower_bounds(o, &lb) < 0 || nlopt_set_upper_bounds(o, &ub) < 0 ||
      nlopt_set_initial_step(o, &step) < 0 || nlopt_set_xtol_abs1(o, options.tolerance) < 0)
    throw std::runtime_error("IntervalChooser: NLopt refused the problem's setup");
}

IntervalChooser::~IntervalChooser() {
  if (impl_ && impl_->opt) nlopt_destroy(impl_->opt);
}
IntervalChooser::IntervalChooser(IntervalChooser&& o) noexcept : impl_(std::move(o.impl_)) {
  if (impl_) impl_->self = this;
}
IntervalChooser& IntervalChooser::operator=(IntervalChooser&& o) noexcept {
  if (this != &o) {
    if (impl_ && impl_->opt) nlopt_destroy(impl_->opt);
    impl_ = std::move(o.impl_);
    if (impl_) impl_->self = this;
  }
  return *this;
}

const IntervalChoiceOptions& IntervalChooser::options() const { return impl_->options; }

double IntervalChooser::cost(double dt, double desired, const CandidateFigures& c) const {
  const IntervalChoiceOptions& o = impl_->options;
  const double acc = c.paddle_acceleration / o.acceleration_scale;
  const double speed = c.checked ? c.motion.joint_speed_ratio : 0.0;
  const double margin = c.checked && std::isfinite(c.motion.position_margin) ? 0.5 - c.motion.position_margin : 0.0;
  const double dev = std::isfinite(desired) ? (dt - desired) / o.tempo_scale : 0.0;
  const double tempo = dev * dev;
  switch (o.cost) {
    case IntervalCost::kPaddleAcceleration: return acc;
    case IntervalCost::kJointSpeed: return speed;
    case IntervalCost::kPositionMargin: return margin;
    case IntervalCost::kTempo: return tempo;
    case IntervalCost::kWeighted:
      return o.weight_acceleration * acc + o.weight_speed * speed + o.weight_margin * margin + o.weight_tempo * tempo;
  }
  return tempo;
}

double IntervalChooser::violation(const CandidateFigures& c) const {
  double out[kConstraints];
  impl_->constraints(c, out);
  double v = -kInf;
  for (double x : out) v = std::max(v, x);
  return v;
}

IntervalDecision IntervalChooser::fixed(double dt, double desired, Evaluate f, void* user) {
  const auto t0 = std::chrono::steady_clock::now();
  IntervalDecision d;
  d.desired = desired;
  d.lo = d.hi = d.interval = dt;
  if (!std::isfinite(dt) || !(dt > 0.0) || f == nullptr) {
    d.status = IntervalStatus::kInvalidRange;
    return d;
  }
  Impl& m = *impl_;
  m.start(dt, dt, desired, f, user, 1);
  m.evaluate(dt);
  m.finish(d, false);
  d.evaluations = m.evaluations;
  d.time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

IntervalDecision IntervalChooser::choose(double lo, double hi, double desired, Evaluate f, void* user) {
  const auto t0 = std::chrono::steady_clock::now();
  IntervalDecision d;
  d.desired = desired;
  d.lo = lo;
  d.hi = hi;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo > 0.0) || hi < lo || f == nullptr) {
    d.status = IntervalStatus::kInvalidRange;
    return d;
  }
  Impl& m = *impl_;
  const IntervalChoiceOptions& o = m.options;
  if (hi - lo < o.tolerance) {
    d = fixed(0.5 * (lo + hi), desired, f, user);
    d.lo = lo;
    d.hi = hi;
    return d;
  }
  // Without a tempo asked for, the tempo cost keeps the middle of the range.
  const double target = std::isfinite(desired) ? std::clamp(desired, lo, hi) : 0.5 * (lo + hi);
  const double tempo_desired = o.cost == IntervalCost::kTempo && !std::isfinite(desired) ? target : desired;
  m.start(lo, hi, tempo_desired, f, user, o.max_evaluations);
  // 1. The desired interval: with the tempo cost and within the limits it is the optimum.
  m.evaluate(target);
  const bool tempo_only = o.cost == IntervalCost::kTempo || (o.cost == IntervalCost::kWeighted &&
                                                             o.weight_acceleration + o.weight_speed + o.weight_margin == 0.0);
  bool done = tempo_only && m.have_feasible && m.best_x == target;
  // 2. A uniform scan of the range.
  for (int k = 0; !done && k < o.scan - 1 && m.evaluations < m.budget; ++k) {
    const double x = o.scan == 2 ? (k == 0 ? lo : hi) : lo + (hi - lo) * static_cast<double>(k) / (o.scan - 2);
    m.evaluate(x);
  }
  // 3. NLopt (COBYLA) from the best point, on the rest of the budget.
  bool converged = done;
  if (!done && m.evaluations < m.budget && m.have_usable) {
    double x = m.have_feasible ? m.best_x : m.least_x;
    double step = 0.5 * (hi - lo) / std::max(1, o.scan);
    step = std::min(step, std::max(x - lo, hi - x));
    nlopt_opt opt = m.opt;
    double lb = lo, ub = hi, fmin = 0.0;
    nlopt_set_lower_bounds(opt, &lb);
    nlopt_set_upper_bounds(opt, &ub);
    nlopt_set_initial_step(opt, &step);
    nlopt_set_maxeval(opt, m.budget - m.evaluations + 1);  // + 1: its first call is at x, already evaluated
    const nlopt_result r = nlopt_optimize(opt, &x, &fmin);
    converged = r == NLOPT_XTOL_REACHED || r == NLOPT_FTOL_REACHED || r == NLOPT_SUCCESS;
  }
  m.finish(d, true);
  d.converged = converged;
  d.evaluations = m.evaluations;
  d.time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

}  // namespace juggler::juggling
