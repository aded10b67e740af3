// The simulated camera (docs/estimation.md): frames of a ball thrown from one paddle to the
// other, 0.5 s at 200 Hz, noise sigma 1 mm along each camera axis, no drop or outlier.
// The mean 3-D error of a Gaussian of sigma s per axis is 2 s sqrt(2 / pi) = 1.596 mm.
#include <cmath>
#include <cstdio>

#include <juggler/ball/dopri5.h>
#include <juggler/sim/camera.h>
using namespace juggler;

int main() {
  sim::CameraOptions options;                          // 200 Hz, 10 ms latency, sigma 1 mm
  options.world_T_camera.translation() = Vec3(0.35, -2.0, 0.3);
  sim::Camera camera(options);                         // validates
  const auto model = ball::make_flight_model(ball::BallParams());
  const ball::BallState x0(Vec3(0.0, 0.0, 0.0), Vec3(1.4, 0.0, 2.45));
  const Vec3 c0(0.0, 0.0, -0.3), c1(0.7, 0.0, -0.3), n0 = Vec3::UnitZ(), n1 = Vec3::UnitZ();
  sim::PaddleDisk disks[2] = {{c0, n0, 0.15}, {c1, n1, 0.15}};   // the paddles, well below the ball
  int exposures = 0, delivered = 0;
  double sum = 0.0, sum2 = 0.0;
  for (double t = camera.next_exposure_time(0.0); t <= 0.5 + 1e-9;
       t = camera.next_exposure_time(t + camera.period() / 2)) {   // on the frame grid
    const Vec3 world_p_ball_at_t = ball::integrate_dopri5(model, x0, 0.0, t, ball::Dopri5Options()).state.p;
    sim::CameraFrame f;
    ++exposures;
    if (camera.expose(t, world_p_ball_at_t, disks, 2, nullptr, f)) {   // f delivered at f.t_delivery
      const double e = (f.world_p - world_p_ball_at_t).norm();
      ++delivered, sum += e, sum2 += e * e;
    }
  }
  const double mean = sum / delivered, sd = std::sqrt(sum2 / delivered - mean * mean);
  const double expected = 2e-3 * std::sqrt(2.0 / 3.141592653589793);
  std::printf("%d of %d frames delivered; mean 3-D error %.3f mm (expected %.3f mm)\n", delivered, exposures,
              1e3 * mean, 1e3 * expected);
  std::printf("within 3 standard errors: %s\n",
              std::abs(mean - expected) < 3.0 * sd / std::sqrt(delivered) ? "yes" : "no");
  return 0;
}
