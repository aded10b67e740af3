// The ball-state estimator on camera frames (docs/estimation.md, "Use in a loop"): one
// flight, frames at 200 Hz with 1 mm noise; the state at the last frame against the truth,
// in the estimator's own standard deviations.
#include <cmath>
#include <cstdio>

#include <juggler/ball/dopri5.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/sim/camera.h>
using namespace juggler;

int main() {
  estimation::EstimatorOptions o;                 // o.model = the planner's flight model
  estimation::BallEstimator estimator(o);
  const Vec3 w0 = Vec3::Zero();                   // the first flight's spin, as the plan predicts it
  estimator.set_spin_prior({w0, Mat3::Identity() * 100.0});
  sim::CameraOptions co;
  co.world_T_camera.translation() = Vec3(0.35, -2.0, 0.3);
  sim::Camera camera(co);
  const ball::BallState x0(Vec3(0.0, 0.0, 0.0), Vec3(1.4, 0.0, 2.45));   // the truth, o.model's flight
  double t_last = 0.0;
  for (double t = camera.next_exposure_time(0.01); t <= 0.45 + 1e-9;
       t = camera.next_exposure_time(t + camera.period() / 2)) {
    sim::CameraFrame f;
    const Vec3 p = ball::integrate_dopri5(o.model, x0, 0.0, t, ball::Dopri5Options()).state.p;
    if (!camera.expose(t, p, nullptr, 0, nullptr, f)) continue;
    // on every delivered frame:
    if (!estimation::usable(estimator.update(f.t_exposure, f.world_p, f.covariance))) return 1;
    t_last = f.t_exposure;
  }
  // to (re)plan: the state and covariance now, or at the coming impact
  ball::BallState x;
  estimation::Mat9 P;
  if (!estimation::usable(estimator.state_at(t_last, x, &P))) return 1;
  const ball::BallState truth = ball::integrate_dopri5(o.model, x0, 0.0, t_last, ball::Dopri5Options()).state;
  const double dp = (x.p - truth.p).norm(), sp = std::sqrt(P.block<3, 3>(0, 0).trace());
  const double dv = (x.v - truth.v).norm(), sv = std::sqrt(P.block<3, 3>(3, 3).trace());
  std::printf("position error %.2f mm (sd %.2f mm), velocity error %.1f mm/s (sd %.1f mm/s)\n", 1e3 * dp, 1e3 * sp,
              1e3 * dv, 1e3 * sv);
  std::printf("within 3 sd: %s\n", dp < 3 * sp && dv < 3 * sv ? "yes" : "no");
  return 0;
}
