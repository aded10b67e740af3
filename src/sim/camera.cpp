// The simulated camera of docs/model.md section 8; see include/juggler/sim/camera.h.
#include <juggler/sim/camera.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <juggler/core/validate.h>

namespace juggler::sim {

namespace {

bool finite_pose(const Eigen::Isometry3d& T) {
  return T.matrix().allFinite() &&
         (T.linear().transpose() * T.linear() - Mat3::Identity()).cwiseAbs().maxCoeff() <= 1e-9 &&
         T.linear().determinant() > 0.0;
}
}  // namespace

void CameraOptions::validate() const {
  const Validator v("CameraOptions");
  v.range("frame_rate", frame_rate, 1.0, 1e4, "a rate in [1, 10000] Hz");
  v.finite("first_exposure", first_exposure, "a finite time (s)");
  v.range("latency", latency, 0.0, 1.0, "a delay in [0, 1] s");
  v.range("clock_offset", clock_offset, -1e6, 1e6, "an offset in [-1e6, 1e6] s");
  v.range("clock_drift", clock_drift, -0.01, 0.01, "a drift in [-0.01, 0.01] (1e-4: 100 ppm)");
  v.range("noise_sigma.x", noise_sigma.x(), 0.0, 0.1, "a standard deviation in [0, 0.1] m");
  v.range("noise_sigma.y", noise_sigma.y(), 0.0, 0.1, "a standard deviation in [0, 0.1] m");
  v.range("noise_sigma.z", noise_sigma.z(), 0.0, 0.1, "a standard deviation in [0, 0.1] m");
  v.require(std::isfinite(drop_probability) && drop_probability >= 0.0 && drop_probability < 1.0,
            "drop_probability", drop_probability, "a probability in [0, 1)");
  v.require(std::isfinite(burst_probability) && burst_probability >= 0.0 && burst_probability < 1.0,
            "burst_probability", burst_probability, "a probability in [0, 1)");
  v.range("mean_burst_length", mean_burst_length, 1.0, 1e6, "a mean length in [1, 1e6] frames");
  v.range("outlier_probability", outlier_probability, 0.0, 1.0, "a probability in [0, 1]");
  v.range("outlier_radius", outlier_radius, 0.0, 10.0, "a radius in [0, 10] m");
  v.range("occlusion_distance", occlusion_distance, 0.0, 1.0, "a distance in [0, 1] m");
  const int fov = static_cast<int>(field_of_view);
  v.require(fov >= 0 && fov <= 2, "field_of_view", fov, "kNone, kRectangular or kCone");
  const char* angle = "a full angle in (0, pi) rad";
  v.require(std::isfinite(fov_horizontal) && fov_horizontal > 0.0 && fov_horizontal < kPi, "fov_horizontal",
            fov_horizontal, angle);
  v.require(std::isfinite(fov_vertical) && fov_vertical > 0.0 && fov_vertical < kPi, "fov_vertical", fov_vertical,
            angle);
  v.require(std::isfinite(fov_cone) && fov_cone > 0.0 && fov_cone < kPi, "fov_cone", fov_cone, angle);
  if (!finite_pose(world_T_camera))
    v.fail("world_T_camera", "expected a finite rigid transform (orthonormal rotation, det +1)");
}

double CameraOptions::burst_fraction() const {
  const double q = 1.0 / mean_burst_length;
  return burst_probability > 0.0 ? burst_probability / (burst_probability + q) : 0.0;
}

double CameraOptions::drop_fraction() const {
  const double b = burst_fraction();
  return b + (1.0 - b) * drop_probability;
}

Camera::Camera(const CameraOptions& options) : options_(options) {
  options_.validate();
  period_ = 1.0 / options_.frame_rate;
  camera_covariance_ = options_.noise_sigma.cwiseAbs2().asDiagonal();
  reset(options_.seed);
}

void Camera::reset(std::uint64_t seed) {
  engine_.seed(seed);
  in_burst_ = false;
  has_last_ = false;
  last_t_ = 0.0;
  index_ = 0;
  counters_ = CameraCounters();
}

double Camera::next_exposure_time(double t) const {
  if (!std::isfinite(t)) return std::numeric_limits<double>::quiet_NaN();
  const double k = std::max(0.0, std::ceil((t - options_.first_exposure) / period_ - 1e-9));
  return options_.first_exposure + k * period_;
}

double Camera::uniform() {
  // 53 random bits, shifted by half an ulp: in (0, 1), never 0 (log below) nor 1.
  return (static_cast<double>(engine_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

void Camera::normals(double* out, int n) {
  for (int i = 0; i + 1 < n; i += 2) {  // Box-Muller: two independent N(0, 1) per pair
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    const double a = 2.0 * kPi * uniform();
    out[i] = r * std::cos(a);
    out[i + 1] = r * std::sin(a);
  }
}

double Camera::distance_to_disk(const Vec3& p, const PaddleDisk& disk) {
  const double nn = disk.world_n.norm();
  const Vec3 n = nn > 0.0 ? Vec3(disk.world_n / nn) : Vec3::UnitZ();
  const Vec3 d = p - disk.world_p_centre;
  const double h = n.dot(d);
  const double q = (d - h * n).norm();  // in-plane distance from the centre
  const double out = std::max(0.0, q - std::max(0.0, disk.radius));
  return std::sqrt(h * h + out * out);
}

namespace {
// The segment o -> p crosses the disk strictly between its ends.
bool blocks_line_of_sight(const Vec3& o, const Vec3& p, const PaddleDisk& disk) {
  const double nn = disk.world_n.norm();
  if (!(nn > 0.0)) return false;
  const Vec3 n = disk.world_n / nn;
  const double a = n.dot(o - disk.world_p_centre), b = n.dot(p - disk.world_p_centre);
  if (!(a * b < 0.0)) return false;  // both ends on one side (or on the plane)
  const double s = a / (a - b);
  const Vec3 x = o + s * (p - o) - disk.world_p_centre;
  return x.norm() <= disk.radius;
}
}  // namespace

bool Camera::expose(double t, const Vec3& world_p_ball, const PaddleDisk* disks, int n_disks,
                    const Eigen::Isometry3d* world_T_camera, CameraFrame& out) {
  out.t_exposure = t;
  out.t_delivery = t + options_.latency;
  out.outlier = false;
  out.index = index_;
  ++counters_.exposures;
  const Eigen::Isometry3d& T = world_T_camera != nullptr ? *world_T_camera : options_.world_T_camera;
  if (!std::isfinite(t) || (has_last_ && !(t > last_t_)) || !world_p_ball.allFinite() || n_disks < 0 ||
      (n_disks > 0 && disks == nullptr) || !T.matrix().allFinite()) {
    out.fate = FrameFate::kInvalidInput;
    out.world_p = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    ++counters_.invalid;
    return false;
  }
  has_last_ = true;
  last_t_ = t;
  ++index_;

  // The same draws for every exposure: burst chain, drop, outlier, 3 noise normals,
  // 3 normals for the outlier direction, 1 uniform for its radius.
  const double u_burst = uniform(), u_drop = uniform(), u_outlier = uniform();
  double g[6];
  normals(g, 6);
  const double u_radius = uniform();
  if (in_burst_) {
    if (u_burst < 1.0 / options_.mean_burst_length) in_burst_ = false;
  } else if (u_burst < options_.burst_probability) {
    in_burst_ = true;
  }

  const Mat3 R = T.linear();
  out.covariance = R * camera_covariance_ * R.transpose();
  out.world_p = world_p_ball;

  bool occluded = false;
  for (int i = 0; i < n_disks && !occluded; ++i) {
    occluded = distance_to_disk(world_p_ball, disks[i]) <= options_.occlusion_distance;
    if (!occluded && options_.occlude_line_of_sight)
      occluded = blocks_line_of_sight(T.translation(), world_p_ball, disks[i]);
  }
  if (occluded) {
    out.fate = FrameFate::kOccluded;
    ++counters_.occluded;
    return false;
  }
  if (options_.field_of_view != FieldOfView::kNone) {
    const Vec3 c = R.transpose() * (world_p_ball - T.translation());  // camera frame
    bool inside = c.z() > 0.0;
    if (inside && options_.field_of_view == FieldOfView::kRectangular) {
      inside = std::abs(std::atan2(c.x(), c.z())) <= 0.5 * options_.fov_horizontal &&
               std::abs(std::atan2(c.y(), c.z())) <= 0.5 * options_.fov_vertical;
    } else if (inside) {
      inside = std::atan2(c.head<2>().norm(), c.z()) <= 0.5 * options_.fov_cone;
    }
    if (!inside) {
      out.fate = FrameFate::kOutOfView;
      ++counters_.out_of_view;
      return false;
    }
  }
  if (in_burst_) {
    out.fate = FrameFate::kBurst;
    ++counters_.burst;
    return false;
  }
  if (u_drop < options_.drop_probability) {
    out.fate = FrameFate::kDropped;
    ++counters_.dropped;
    return false;
  }
  if (u_outlier < options_.outlier_probability) {
    Vec3 dir(g[3], g[4], g[5]);
    const double dn = dir.norm();
    dir = dn > 0.0 ? Vec3(dir / dn) : Vec3::UnitX();
    out.world_p = world_p_ball + options_.outlier_radius * std::cbrt(u_radius) * dir;
    out.outlier = true;
    out.fate = FrameFate::kOutlier;
    ++counters_.outliers;
    return true;
  }
  out.world_p = world_p_ball + R * options_.noise_sigma.cwiseProduct(Vec3(g[0], g[1], g[2]));
  out.fate = FrameFate::kSeen;
  ++counters_.seen;
  return true;
}

}  // namespace juggler::sim
