// The simulated camera (docs/model.md section 8, include/juggler/sim/camera.h): noise
// statistics against the configured covariance, exact frame timing and latency, drop,
// burst and outlier statistics within binomial / geometric bands, occlusion and field of
// view by geometry, determinism, and bad options named. Statistical bands are 5 standard
// deviations (a false failure about once in 2 million runs per check).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <juggler/ball/dopri5.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/sim/camera.h>

using namespace juggler;
using ::testing::HasSubstr;

namespace {

// A camera pose: z (optical axis) along world +x, x along world +y, at (-2, 0, 0.5).
Eigen::Isometry3d side_camera() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Mat3 R;
  R.col(0) = Vec3::UnitY();
  R.col(1) = Vec3::UnitZ();
  R.col(2) = Vec3::UnitX();
  T.linear() = R;
  T.translation() = Vec3(-2.0, 0.0, 0.5);
  return T;
}

// Runs n exposures on the frame grid at a fixed ball; returns the fates.
std::vector<sim::CameraFrame> run(sim::Camera& cam, int n, const Vec3& p = Vec3(0, 0, 1)) {
  std::vector<sim::CameraFrame> frames(static_cast<std::size_t>(n));
  double t = cam.next_exposure_time(0.0);
  for (int k = 0; k < n; ++k) {
    cam.expose(t, p, nullptr, 0, nullptr, frames[static_cast<std::size_t>(k)]);
    t = cam.next_exposure_time(t + 0.5 * cam.period());
  }
  return frames;
}
}  // namespace

TEST(Camera, NoiseMatchesTheConfiguredCovariance) {
  sim::CameraOptions o;
  o.noise_sigma = Vec3(1e-3, 2e-3, 4e-3);  // depth (camera z) worst
  // a camera pose with a generic rotation
  o.world_T_camera = Eigen::Isometry3d::Identity();
  o.world_T_camera.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  o.seed = 42;
  sim::Camera cam(o);
  const Mat3 R = o.world_T_camera.linear();
  Mat3 expected = R * o.noise_sigma.cwiseAbs2().asDiagonal() * R.transpose();
  const Eigen::LLT<Mat3> llt(expected);
  const int n = 40000;
  const Vec3 truth(0.3, -0.1, 0.8);
  Vec3 mean = Vec3::Zero();
  Mat3 S = Mat3::Zero();
  double chi2 = 0.0;
  const std::vector<sim::CameraFrame> frames = run(cam, n, truth);
  for (const sim::CameraFrame& f : frames) {
    ASSERT_EQ(f.fate, sim::FrameFate::kSeen);
    ASSERT_LE((f.covariance - expected).cwiseAbs().maxCoeff(), 1e-18);
    const Vec3 z = llt.matrixL().solve(f.world_p - truth);  // whitened: N(0, I)
    mean += z / n;
    S += z * z.transpose() / n;
    chi2 += z.squaredNorm();
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(mean[i]), 5.0 / std::sqrt(n)) << i;
    EXPECT_LT(std::abs(S(i, i) - 1.0), 5.0 * std::sqrt(2.0 / n)) << i;  // var of z^2 is 2
    for (int j = 0; j < i; ++j) EXPECT_LT(std::abs(S(i, j)), 5.0 / std::sqrt(n)) << i << j;
  }
  // chi2(3n): mean 3n, sd sqrt(6n)
  EXPECT_LT(std::abs(chi2 - 3.0 * n), 5.0 * std::sqrt(6.0 * n));
  // the depth axis (camera z) carries the large sigma in the world frame
  const Vec3 depth_axis = R.col(2);
  double depth_var = 0.0;
  for (const sim::CameraFrame& f : frames) depth_var += std::pow(depth_axis.dot(f.world_p - truth), 2) / n;
  EXPECT_NEAR(depth_var / (4e-3 * 4e-3), 1.0, 5.0 * std::sqrt(2.0 / n));
}

TEST(Camera, FrameTimingAndLatencyAreExact) {
  sim::CameraOptions o;
  o.frame_rate = 200.0;
  o.latency = 0.010;
  o.first_exposure = 0.0025;
  sim::Camera cam(o);
  EXPECT_DOUBLE_EQ(cam.period(), 0.005);
  EXPECT_DOUBLE_EQ(cam.next_exposure_time(-1.0), 0.0025);   // no exposure before the first
  EXPECT_DOUBLE_EQ(cam.next_exposure_time(0.0025), 0.0025);  // on the grid: itself
  EXPECT_DOUBLE_EQ(cam.next_exposure_time(0.0026), 0.0075);
  EXPECT_DOUBLE_EQ(cam.next_exposure_time(1.0), 1.0025);
  EXPECT_TRUE(std::isnan(cam.next_exposure_time(std::numeric_limits<double>::infinity())));
  // one simulated second on 1 ms ticks: exposures at the ticks that reach the grid
  int count = 0;
  double t_next = cam.next_exposure_time(0.0), last = -1.0;
  for (int tick = 0; tick <= 1000; ++tick) {
    const double t = tick * 1e-3;
    if (t + 1e-12 < t_next) continue;
    sim::CameraFrame f;
    ASSERT_TRUE(cam.expose(t_next, Vec3(0, 0, 1), nullptr, 0, nullptr, f));
    EXPECT_DOUBLE_EQ(f.t_exposure, 0.0025 + count * 0.005);
    EXPECT_EQ(f.t_delivery, f.t_exposure + 0.010);
    EXPECT_EQ(f.index, count);
    if (last >= 0.0) {
      EXPECT_NEAR(f.t_exposure - last, 0.005, 1e-12);
    }
    last = f.t_exposure;
    ++count;
    t_next = cam.next_exposure_time(t_next + 0.5 * cam.period());
  }
  EXPECT_EQ(count, 200);  // 0.0025 ... 0.9975
}

TEST(Camera, IndependentDropRateWithinBand) {
  sim::CameraOptions o;
  o.drop_probability = 0.1;
  o.seed = 7;
  sim::Camera cam(o);
  const int n = 100000;
  const std::vector<sim::CameraFrame> frames = run(cam, n);
  long dropped = 0;
  for (const sim::CameraFrame& f : frames) dropped += f.fate == sim::FrameFate::kDropped;
  const double p = 0.1, sd = std::sqrt(p * (1 - p) / n);
  EXPECT_NEAR(static_cast<double>(dropped) / n, p, 5 * sd);
  EXPECT_EQ(cam.counters().dropped, dropped);
  EXPECT_EQ(cam.counters().seen, n - dropped);
  // independence: after a drop, the next frame is dropped with probability p too
  long after = 0, both = 0;
  for (int k = 1; k < n; ++k)
    if (frames[k - 1].fate == sim::FrameFate::kDropped) {
      ++after;
      both += frames[k].fate == sim::FrameFate::kDropped;
    }
  EXPECT_NEAR(static_cast<double>(both) / after, p, 5 * std::sqrt(p * (1 - p) / after));
}

TEST(Camera, BurstFractionAndLengthWithinBand) {
  sim::CameraOptions o;
  o.burst_probability = 0.01;
  o.mean_burst_length = 4.0;
  o.seed = 11;
  sim::Camera cam(o);
  const int n = 200000;
  const std::vector<sim::CameraFrame> frames = run(cam, n);
  std::vector<int> runs;
  int len = 0;
  long lost = 0;
  for (const sim::CameraFrame& f : frames) {
    ASSERT_NE(f.fate, sim::FrameFate::kDropped);  // no independent drops configured
    if (f.fate == sim::FrameFate::kBurst) {
      ++len;
      ++lost;
    } else if (len > 0) {
      runs.push_back(len);
      len = 0;
    }
  }
  // stationary fraction p / (p + q), q = 1/L; the chain's frames are correlated, so the
  // band uses the variance of a two-state chain's occupation: pi(1-pi)(1+lambda)/(1-lambda) / n,
  // lambda = 1 - p - q its second eigenvalue.
  const double p = 0.01, q = 0.25, pi = p / (p + q), lambda = 1 - p - q;
  EXPECT_NEAR(o.burst_fraction(), pi, 1e-15);
  const double sd = std::sqrt(pi * (1 - pi) * (1 + lambda) / (1 - lambda) / n);
  EXPECT_NEAR(static_cast<double>(lost) / n, pi, 5 * sd);
  // burst lengths: geometric, mean 1/q = 4, variance (1-q)/q^2 = 12
  ASSERT_GT(runs.size(), 1000u);
  double mean = 0.0;
  long ones = 0;
  for (int r : runs) {
    mean += static_cast<double>(r) / runs.size();
    ones += r == 1;
  }
  EXPECT_NEAR(mean, 4.0, 5 * std::sqrt(12.0 / runs.size()));
  EXPECT_NEAR(static_cast<double>(ones) / runs.size(), q, 5 * std::sqrt(q * (1 - q) / runs.size()));
}

TEST(Camera, OutlierRateAndDistanceDistribution) {
  sim::CameraOptions o;
  o.outlier_probability = 0.2;
  o.outlier_radius = 0.05;
  o.seed = 3;
  sim::Camera cam(o);
  const int n = 50000;
  const Vec3 truth(0.1, 0.2, 0.3);
  const std::vector<sim::CameraFrame> frames = run(cam, n, truth);
  std::vector<double> d;
  Vec3 mean_dir = Vec3::Zero();
  for (const sim::CameraFrame& f : frames) {
    EXPECT_EQ(f.outlier, f.fate == sim::FrameFate::kOutlier);
    if (!f.outlier) continue;
    const Vec3 e = f.world_p - truth;
    d.push_back(e.norm() / o.outlier_radius);
    mean_dir += e.normalized();
  }
  const double p = 0.2;
  EXPECT_NEAR(static_cast<double>(d.size()) / n, p, 5 * std::sqrt(p * (1 - p) / n));
  // uniform in the ball: P(|e| <= r R) = r^3; Kolmogorov-Smirnov at the 1e-6 level (2.68 / sqrt(m))
  std::sort(d.begin(), d.end());
  const double m = static_cast<double>(d.size());
  double ks = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    ASSERT_LE(d[i], 1.0 + 1e-12);
    const double F = d[i] * d[i] * d[i];
    ks = std::max({ks, std::abs(F - i / m), std::abs(F - (i + 1) / m)});
  }
  EXPECT_LT(ks, 2.68 / std::sqrt(m));
  // isotropic directions: each component of a uniform unit vector has variance 1/3
  mean_dir /= m;
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(mean_dir[i]), 5 * std::sqrt(1.0 / 3.0 / m));
}

TEST(Camera, DistanceToDiskClosedForm) {
  sim::PaddleDisk disk;
  disk.world_p_centre = Vec3(1, 2, 3);
  disk.world_n = Vec3(0, 0, 2);  // not unit: the camera normalises
  disk.radius = 0.15;
  EXPECT_NEAR(sim::Camera::distance_to_disk(Vec3(1, 2, 3.05), disk), 0.05, 1e-15);
  EXPECT_NEAR(sim::Camera::distance_to_disk(Vec3(1.1, 2, 2.97), disk), 0.03, 1e-15);   // above the face
  EXPECT_NEAR(sim::Camera::distance_to_disk(Vec3(1.18, 2, 3.04), disk), 0.05, 1e-15);  // beyond the rim: 3-4-5
  EXPECT_NEAR(sim::Camera::distance_to_disk(Vec3(1, 2.25, 3), disk), 0.10, 1e-15);     // in the plane
}

TEST(Camera, OcclusionByPaddleGeometry) {
  sim::CameraOptions o;
  o.occlusion_distance = 0.04;
  sim::Camera cam(o);
  sim::PaddleDisk disks[2];
  disks[0].world_p_centre = Vec3::Zero();
  disks[1].world_p_centre = Vec3(0.7, 0, 0.1);
  disks[1].world_n = Vec3(-1, 0, 1).normalized();  // a tilted paddle
  struct Case { Vec3 p; bool seen; };
  const Case cases[] = {
      {Vec3(0, 0, 0.039), false}, {Vec3(0, 0, 0.041), true},          // above the first face
      {Vec3(0.17, 0, 0.03), false}, {Vec3(0.18, 0, 0.03), true},       // beyond its rim: sqrt(0.02^2+0.03^2) = 0.036, 0.042
      {Vec3(0.7, 0, 0.1) + 0.035 * disks[1].world_n, false},           // on the tilted face
      {Vec3(0.7, 0, 0.1) + 0.045 * disks[1].world_n, true},
      {Vec3(0.3, 0, 0.5), true}};
  double t = 0.0;
  for (const Case& c : cases) {
    sim::CameraFrame f;
    EXPECT_EQ(cam.expose(t, c.p, disks, 2, nullptr, f), c.seen) << c.p.transpose();
    EXPECT_EQ(f.fate, c.seen ? sim::FrameFate::kSeen : sim::FrameFate::kOccluded);
    t += cam.period();
  }
  EXPECT_EQ(cam.counters().occluded, 3);
  // line of sight: a camera below the paddle sees the ball above it through the disk
  o.occlude_line_of_sight = true;
  o.world_T_camera.translation() = Vec3(0, 0, -1);
  sim::Camera below(o);
  sim::CameraFrame f;
  EXPECT_FALSE(below.expose(0.0, Vec3(0.0, 0, 0.5), disks, 1, nullptr, f));   // crosses z = 0 at the centre
  EXPECT_EQ(f.fate, sim::FrameFate::kOccluded);
  EXPECT_TRUE(below.expose(0.005, Vec3(0.5, 0, 0.5), disks, 1, nullptr, f));  // crosses at x = 1/3 > 0.15
  EXPECT_FALSE(below.expose(0.010, Vec3(0.2, 0, 0.5), disks, 1, nullptr, f)); // crosses at x = 0.133 < 0.15
}

TEST(Camera, FieldOfViewOnAMovingFrame) {
  sim::CameraOptions o;
  o.field_of_view = sim::FieldOfView::kRectangular;
  o.fov_horizontal = 1.0;  // +-0.5 rad about camera y (camera x direction)
  o.fov_vertical = 0.6;    // +-0.3 rad (camera y direction)
  sim::Camera cam(o);
  const Eigen::Isometry3d T = side_camera();  // looks along world +x from (-2, 0, 0.5)
  // camera x = world y, camera y = world z; depth 2 m to the world point (0, *, *)
  struct Case { double ax, ay; bool seen; };
  const Case cases[] = {{0.0, 0.0, true}, {0.49, 0.0, true}, {0.51, 0.0, false}, {-0.51, 0.0, false},
                        {0.0, 0.29, true}, {0.0, -0.31, false}, {0.4, 0.25, true}};
  double t = 0.0;
  for (const Case& c : cases) {
    const Vec3 p(0.0, 2.0 * std::tan(c.ax), 0.5 + 2.0 * std::tan(c.ay));
    sim::CameraFrame f;
    EXPECT_EQ(cam.expose(t, p, nullptr, 0, &T, f), c.seen) << c.ax << " " << c.ay;
    EXPECT_EQ(f.fate, c.seen ? sim::FrameFate::kSeen : sim::FrameFate::kOutOfView);
    t += cam.period();
  }
  sim::CameraFrame f;
  EXPECT_FALSE(cam.expose(t, Vec3(-3, 0, 0.5), nullptr, 0, &T, f));  // behind the camera
  EXPECT_EQ(f.fate, sim::FrameFate::kOutOfView);
  t += cam.period();
  // the same point seen once the frame turns towards it (the gaze follows the ball)
  const Vec3 p(0.0, 2.0 * std::tan(0.8), 0.5);
  EXPECT_FALSE(cam.expose(t, p, nullptr, 0, &T, f));
  t += cam.period();
  Eigen::Isometry3d turned = T;
  turned.linear() = Eigen::AngleAxisd(0.8, Vec3::UnitZ()).toRotationMatrix() * T.linear();
  EXPECT_TRUE(cam.expose(t, p, nullptr, 0, &turned, f));
  // the noise is then oriented by the moving frame
  EXPECT_LE((f.covariance - turned.linear() * o.noise_sigma.cwiseAbs2().asDiagonal() * turned.linear().transpose())
                .cwiseAbs()
                .maxCoeff(),
            1e-20);
  // a cone of full angle 1 rad
  o.field_of_view = sim::FieldOfView::kCone;
  o.fov_cone = 1.0;
  sim::Camera cone(o);
  const double a = 0.49;  // off-axis angle, in an oblique direction
  const Vec3 dir_in(0.0, std::sin(a) * std::cos(1.0), std::sin(a) * std::sin(1.0));
  EXPECT_TRUE(cone.expose(0.0, T.translation() + 2.0 * (std::cos(a) * Vec3::UnitX() + dir_in), nullptr, 0, &T, f));
  const double b = 0.51;
  const Vec3 dir_out(0.0, std::sin(b) * std::cos(1.0), std::sin(b) * std::sin(1.0));
  EXPECT_FALSE(cone.expose(0.005, T.translation() + 2.0 * (std::cos(b) * Vec3::UnitX() + dir_out), nullptr, 0, &T, f));
}

TEST(Camera, DeterministicForASeed) {
  sim::CameraOptions o;
  o.drop_probability = 0.05;
  o.burst_probability = 0.02;
  o.outlier_probability = 0.05;
  o.seed = 123;
  sim::Camera a(o), b(o);
  const std::vector<sim::CameraFrame> fa = run(a, 2000), fb = run(b, 2000);
  int differ_p = 0;
  for (std::size_t k = 0; k < fa.size(); ++k) {
    EXPECT_EQ(fa[k].fate, fb[k].fate);
    EXPECT_EQ(fa[k].world_p, fb[k].world_p);  // bit for bit
  }
  // reset replays the stream
  a.reset(123);
  const std::vector<sim::CameraFrame> fr = run(a, 2000);
  for (std::size_t k = 0; k < fa.size(); ++k) EXPECT_EQ(fa[k].world_p, fr[k].world_p);
  // another seed gives other frames
  o.seed = 124;
  sim::Camera c(o);
  const std::vector<sim::CameraFrame> fc = run(c, 2000);
  for (std::size_t k = 0; k < fa.size(); ++k) differ_p += fa[k].world_p != fc[k].world_p;
  EXPECT_GT(differ_p, 1900);
  // the same draws for every exposure: a frame lost to occlusion does not shift the noise
  // of the frames after it
  sim::CameraOptions plain;
  plain.seed = 5;
  sim::Camera x(plain), y(plain);
  sim::PaddleDisk disk;
  disk.world_p_centre = Vec3(0, 0, 1);
  for (int k = 0; k < 20; ++k) {
    sim::CameraFrame fx, fy;
    x.expose(k * 0.005, Vec3(0, 0, 1), nullptr, 0, nullptr, fx);
    y.expose(k * 0.005, Vec3(0, 0, 1), &disk, k == 5 ? 1 : 0, nullptr, fy);
    if (k == 5) {
      EXPECT_EQ(fy.fate, sim::FrameFate::kOccluded);
    } else {
      EXPECT_EQ(fx.world_p, fy.world_p) << k;
    }
  }
}

TEST(Camera, BadInputGivesNoFrame) {
  sim::Camera cam;
  sim::CameraFrame f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cam.expose(0.0, Vec3(nan, 0, 0), nullptr, 0, nullptr, f));
  EXPECT_EQ(f.fate, sim::FrameFate::kInvalidInput);
  EXPECT_FALSE(cam.expose(nan, Vec3(0, 0, 1), nullptr, 0, nullptr, f));
  EXPECT_EQ(f.fate, sim::FrameFate::kInvalidInput);
  EXPECT_TRUE(cam.expose(0.01, Vec3(0, 0, 1), nullptr, 0, nullptr, f));
  EXPECT_FALSE(cam.expose(0.01, Vec3(0, 0, 1), nullptr, 0, nullptr, f));  // time not after the last
  EXPECT_EQ(f.fate, sim::FrameFate::kInvalidInput);
  EXPECT_FALSE(cam.expose(0.005, Vec3(0, 0, 1), nullptr, 0, nullptr, f));
  EXPECT_FALSE(cam.expose(0.02, Vec3(0, 0, 1), nullptr, 3, nullptr, f));  // disks missing
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = nan;
  EXPECT_FALSE(cam.expose(0.03, Vec3(0, 0, 1), nullptr, 0, &bad, f));
  EXPECT_EQ(cam.counters().invalid, 6);
  EXPECT_TRUE(cam.expose(0.04, Vec3(0, 0, 1), nullptr, 0, nullptr, f));  // recovers
  EXPECT_STREQ(sim::to_string(sim::FrameFate::kOccluded), "occluded: near or behind a paddle");
  EXPECT_TRUE(sim::delivered(sim::FrameFate::kOutlier));
  EXPECT_FALSE(sim::delivered(sim::FrameFate::kDropped));
}

TEST(Camera, BadOptionsNameTheField) {
  struct Case { const char* field; void (*set)(sim::CameraOptions&); };
  const Case cases[] = {
      {"CameraOptions.frame_rate", [](sim::CameraOptions& o) { o.frame_rate = 0.5; }},
      {"CameraOptions.first_exposure", [](sim::CameraOptions& o) { o.first_exposure = std::numeric_limits<double>::infinity(); }},
      {"CameraOptions.latency", [](sim::CameraOptions& o) { o.latency = -0.001; }},
      {"CameraOptions.noise_sigma.z", [](sim::CameraOptions& o) { o.noise_sigma.z() = std::numeric_limits<double>::quiet_NaN(); }},
      {"CameraOptions.noise_sigma.x", [](sim::CameraOptions& o) { o.noise_sigma.x() = -1e-3; }},
      {"CameraOptions.drop_probability", [](sim::CameraOptions& o) { o.drop_probability = 1.0; }},
      {"CameraOptions.burst_probability", [](sim::CameraOptions& o) { o.burst_probability = -0.1; }},
      {"CameraOptions.mean_burst_length", [](sim::CameraOptions& o) { o.mean_burst_length = 0.5; }},
      {"CameraOptions.outlier_probability", [](sim::CameraOptions& o) { o.outlier_probability = 1.5; }},
      {"CameraOptions.outlier_radius", [](sim::CameraOptions& o) { o.outlier_radius = -0.05; }},
      {"CameraOptions.occlusion_distance", [](sim::CameraOptions& o) { o.occlusion_distance = 2.0; }},
      {"CameraOptions.field_of_view", [](sim::CameraOptions& o) { o.field_of_view = static_cast<sim::FieldOfView>(7); }},
      {"CameraOptions.fov_horizontal", [](sim::CameraOptions& o) { o.fov_horizontal = 3.5; }},
      {"CameraOptions.fov_vertical", [](sim::CameraOptions& o) { o.fov_vertical = 0.0; }},
      {"CameraOptions.fov_cone", [](sim::CameraOptions& o) { o.fov_cone = -1.0; }},
      {"CameraOptions.world_T_camera", [](sim::CameraOptions& o) { o.world_T_camera.linear() *= 2.0; }},
  };
  for (const Case& c : cases) {
    sim::CameraOptions o;
    c.set(o);
    try {
      sim::Camera cam(o);
      ADD_FAILURE() << "expected std::invalid_argument for " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), ::testing::AnyOf(HasSubstr(std::string(c.field) + " ="), HasSubstr(std::string(c.field) + ":")));
    }
  }
  EXPECT_NO_THROW(sim::CameraOptions().validate());
}

TEST(Camera, FramesFeedTheEstimator) {
  // The camera's frames (anisotropic noise on a rotated camera, 2 % drops in bursts, 1 %
  // outliers, the ball hidden near the paddles) through the estimator: over 200 seeded
  // flights the mean NEES of (p, v) at the last fitted frame stays in [0.9 d, 1.1 d] x
  // (band of chi2(200 * 6) / 200: [5.53, 6.49]), with the frames' own world covariances.
  const ball::FlightModel<> model = ball::make_flight_model(ball::BallParams());
  sim::CameraOptions o;
  o.noise_sigma = Vec3(0.8e-3, 0.8e-3, 2e-3);
  o.world_T_camera = side_camera();
  o.burst_probability = 0.005;
  o.drop_probability = 0.01;
  o.outlier_probability = 0.01;
  sim::PaddleDisk disks[2];
  disks[1].world_p_centre = Vec3(0.7, -0.05, 0.1);
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double nees = 0.0;
  const int flights = 200;
  int seen = 0, occluded = 0;
  for (int i = 0; i < flights; ++i) {
    o.seed = 100 + i;
    sim::Camera cam(o);
    const double T = 0.5 + 0.1 * u(rng);
    Vec3 v0 = (disks[1].world_p_centre - disks[0].world_p_centre) / T;
    v0.z() += 0.5 * kGravity * T;
    v0.head<2>() *= 1.04;
    const ball::BallState x0(Vec3(0, 0, 0.03), v0, Vec3(20 * u(rng), 20 * u(rng), 20 * u(rng)));
    estimation::BallEstimator e;
    e.set_spin_prior({x0.w, Mat3::Identity() * 100.0});
    ball::Dopri5Options dopt;
    dopt.rtol = dopt.atol = 1e-12;
    double t = cam.next_exposure_time(0.0);
    ball::BallState truth_last;
    for (; t < T; t = cam.next_exposure_time(t + 0.5 * cam.period())) {
      const ball::BallState x = t > 0.0 ? ball::integrate_dopri5(model, x0, 0.0, t, dopt).state : x0;
      sim::CameraFrame f;
      if (!cam.expose(t, x.p, disks, 2, nullptr, f)) continue;
      const estimation::EstimatorStatus st = e.update(f.t_exposure, f.world_p, f.covariance);
      ASSERT_TRUE(estimation::usable(st)) << estimation::to_string(st);
      if (e.has_estimate() && e.estimate().t == f.t_exposure) truth_last = x;
    }
    seen += static_cast<int>(cam.counters().seen);
    occluded += static_cast<int>(cam.counters().occluded);
    ASSERT_TRUE(e.has_estimate());
    ASSERT_EQ(e.estimate().windows, 1);
    Vec6 err;
    err << e.estimate().state.p - truth_last.p, e.estimate().state.v - truth_last.v;
    nees += err.dot(e.estimate().covariance.topLeftCorner<6, 6>().ldlt().solve(err)) / flights;
  }
  std::printf("camera -> estimator: mean NEES %.3f over %d flights (%d frames seen, %d occluded)\n", nees, flights,
              seen, occluded);
  EXPECT_GT(occluded, 2 * flights);  // the ball near the paddles at both ends
  EXPECT_GE(nees, 5.4);
  EXPECT_LE(nees, 6.6);
}
