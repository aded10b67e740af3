// A robust fit with the library's Levenberg-Marquardt (docs/nls.md): a ball's track from
// 64 camera frames (3-D positions, 2 mm noise, three frames 0.3 m off), fitted by
// p0 + v0 t + g t^2 / 2 with a Cauchy loss on each frame's squared 3-D distance.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <juggler/nls/covariance.h>
#include <juggler/nls/levenberg_marquardt.h>

struct Track {  // 3-D camera positions of up to 64 frames: blocks of 3 residuals
  static constexpr int NUM_PARAMETERS = 6, NUM_RESIDUALS = Eigen::Dynamic, MAX_RESIDUALS = 3 * 64;
  const std::vector<double>& t;  // frame times
  const std::vector<double>& p;  // measured positions, 3 per frame
  int NumResiduals() const { return 3 * static_cast<int>(t.size()); }
  template <typename T> bool operator()(const T* x, T* r) const {
    for (std::size_t k = 0; k < t.size(); ++k)
      for (int i = 0; i < 3; ++i)
        r[3 * k + i] = x[i] + x[3 + i] * t[k] - (i == 2 ? 0.5 * 9.81 * t[k] * t[k] : 0.0) - p[3 * k + i];
    return true;
  }
};

int main() {
  const double truth[6] = {0.1, -0.2, 1.0, 0.5, 0.3, 3.0};  // p0 (m), v0 (m/s)
  std::vector<double> t, p;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.002);
  for (int k = 0; k < 64; ++k) {
    t.push_back(k / 120.0);
    for (int i = 0; i < 3; ++i)
      p.push_back(truth[i] + truth[3 + i] * t[k] - (i == 2 ? 0.5 * 9.81 * t[k] * t[k] : 0.0) + noise(rng));
  }
  for (int k : {7, 30, 51}) p[3 * k] += 0.3, p[3 * k + 2] -= 0.3;  // outliers
  const Track track{t, p};

  juggler::nls::LmOptions o;
  o.loss = {juggler::nls::LossKind::kCauchy, 0.01};  // bends at 1 cm
  o.loss_block_size = 3;                             // rho of the squared 3-D distance
  juggler::nls::LevenbergMarquardt<Track> lm(o);     // keep it: it is the workspace
  juggler::nls::LevenbergMarquardt<Track>::ParameterVector x = decltype(x)::Zero();
  const auto s = lm.solve(track, x);
  Eigen::Matrix<double, 6, 6> cov;
  const auto c = lm.covariance(cov);                 // s2 (J^T J)^-1 at x
  if (!juggler::nls::usable(s.status) || !juggler::nls::usable(c.status)) return 1;
  const auto sd = juggler::nls::standard_deviations(cov);
  double worst = 0.0;  // |estimate - truth| / sd, the worst parameter
  for (int j = 0; j < 6; ++j) worst = std::max(worst, std::abs(x[j] - truth[j]) / sd[j]);
  std::printf("p0 = (%.4f, %.4f, %.4f) m, v0 = (%.4f, %.4f, %.4f) m/s\n", x[0], x[1], x[2], x[3], x[4], x[5]);
  std::printf("worst error %.2f sd; within 5 sd of the truth: %s\n", worst, worst < 5.0 ? "yes" : "no");
  return 0;
}
