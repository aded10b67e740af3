// A robot's program built against the package, linking juggler::runtime alone (no
// simulator, no yaml-cpp): the executive, fed a ball that does exactly what each plan
// says, against a small plant of its own (kinematic paddles that are the commanded
// references). It checks that every impact is planned in turn, that the paddle the plan
// names is at its hitting pose at the planned time (1e-9 m), and that the loop finishes.
#include <cmath>
#include <cstdio>
#include <memory>

#include <juggler/juggling/juggler.h>
#include <juggler/runtime/ball_source.h>
#include <juggler/runtime/executive.h>

int main() {
  using namespace juggler;
  juggling::JugglerConfig config;  // case 1 of the paper (docs/model.md section 7)
  config.schedule.intervals = {0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  config.schedule.rule = juggling::TargetRule::kPreviousImpact;
  auto queue = std::make_shared<runtime::ReportQueue>();
  runtime::ExecutiveOptions options;  // 1 kHz
  runtime::Executive exec(std::make_unique<juggling::Juggler>(juggling::make_default_juggler(config)), queue, nullptr,
                          options);
  const ball::BallState initial(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05), Vec3::Zero());
  if (exec.start(0.0, initial) != runtime::ExecutiveStatus::kOk) {
    std::printf("runtime consumer: start failed: %s\n", exec.message().c_str());
    return 1;
  }
  runtime::JointState none;
  runtime::JointCommand command;
  double worst = 0.0;
  int hits = 0;
  for (long k = 0; k < 5000 && hits < 10; ++k) {
    const double t = static_cast<double>(k) * options.dt;
    if (exec.service(t) != runtime::ExecutiveStatus::kOk || exec.tick(t, none, command) != runtime::ExecutiveStatus::kOk) {
      std::printf("runtime consumer: failed at t = %g: %s\n", t, exec.message().c_str());
      return 1;
    }
    // The plant: the coming impact happens when the plan says, where it says.
    const juggling::ImpactRecord* r = exec.loop().record(exec.loop().planned_impacts());
    if (r && r->index == hits + 1 && t + options.dt > r->planned_time) {
      planning::MotionSample s;
      exec.command_reference(r->paddle, r->planned_time, s);
      worst = std::fmax(worst, (s.position - r->plan.world_p_paddle).norm());
      runtime::BallReport rep;
      rep.impact = ++hits;
      rep.t_impact = rep.t_state = r->planned_time;
      rep.t_deliver = t + options.dt;
      rep.state = ball::BallState(r->plan.p_imp, r->plan.v_plus, r->plan.w_plus);
      if (!queue->push(rep)) return 1;
    }
  }
  const bool ok = hits == 10 && worst < 1e-9 && exec.stats().plans == 10;
  std::printf("runtime consumer: impacts=%d worst_paddle_error_m=%.3g plans=%d ticks=%ld %s\n", hits, worst,
              exec.stats().plans, exec.stats().ticks, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
