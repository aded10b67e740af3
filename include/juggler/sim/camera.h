#pragma once
// A simulated camera that reports the ball centre as a 3-D position in the world frame
// (a triangulating stereo head seen as one sensor), docs/model.md section 8 and
// docs/estimation.md ("Camera"):
//
//   sim::CameraOptions o;                 // 200 Hz, 10 ms latency, sigma 1 mm
//   o.drop_probability = 0.02;            // independent drops
//   o.outlier_probability = 0.01;         // uniform in a 5 cm ball around the truth
//   sim::Camera camera(o);                // validates (throws std::invalid_argument)
//   double t = camera.next_exposure_time(0.0);
//   sim::CameraFrame f;
//   if (camera.expose(t, world_p_ball, disks, 2, &world_T_gaze, f)) ... f delivered at f.t_delivery
//   t = camera.next_exposure_time(t + camera.period() / 2);
//
// Per exposure, in this order: the ball is lost when it lies within occlusion_distance of
// a paddle disk (or, optionally, behind one on the line of sight), outside the field of
// view, in a burst of drops (a two-state Gilbert-Elliott chain: a burst starts with
// burst_probability per frame and ends with probability 1 / mean_burst_length per frame,
// so bursts last mean_burst_length frames on average), or dropped independently
// (drop_probability). A frame that survives is an outlier with outlier_probability (a
// point uniform in the ball of radius outlier_radius around the truth, no noise), else the
// truth plus Gaussian noise N(0, R diag(sigma^2) R^T), R the camera's orientation, sigma
// given along the camera axes (x, y lateral; z, the optical axis, depth).
//
// Random numbers: std::mt19937_64 (its output sequence is fixed by the standard) and our
// own transforms (53-bit uniforms, Box-Muller normals), not std:: distributions, whose
// algorithms differ between standard libraries: a seed gives the same frames everywhere.
// Every exposure draws the same count of numbers whatever its fate, so a frame lost to
// geometry does not shift the noise of the frames after it.
// expose() never allocates and never throws.
#include <cstdint>
#include <random>

#include <Eigen/Geometry>

#include <juggler/core/status.h>
#include <juggler/core/types.h>

namespace juggler::sim {

/// A paddle's hitting surface as the camera sees it: a disk.
struct PaddleDisk {
  Vec3 world_p_centre = Vec3::Zero();
  Vec3 world_n = Vec3::UnitZ();  ///< normal (normalised by the camera)
  double radius = 0.15;          ///< m
};

enum class FieldOfView : int {
  kNone = 0,         ///< sees everywhere
  kRectangular = 1,  ///< |atan(x/z)| <= fov_horizontal/2 and |atan(y/z)| <= fov_vertical/2, z > 0
  kCone = 2,         ///< angle to the optical axis (camera z) <= fov_cone/2
};

struct CameraOptions {
  double frame_rate = 200.0;         ///< Hz, in [1, 10000]
  double first_exposure = 0.0;       ///< s, finite: exposures at first_exposure + k / frame_rate, k >= 0
  double latency = 0.010;            ///< s, in [0, 1]: exposure -> delivery
  Vec3 noise_sigma = Vec3::Constant(1e-3);  ///< m, each in [0, 0.1]: along camera x, y, z (depth)
  double drop_probability = 0.0;     ///< in [0, 1): independent drop of each frame
  double burst_probability = 0.0;    ///< in [0, 1): per frame, chance that a burst of drops starts
  double mean_burst_length = 3.0;    ///< frames, in [1, 1e6]: mean length of a burst
  double outlier_probability = 0.0;  ///< in [0, 1]
  double outlier_radius = 0.05;      ///< m, in [0, 10]: outliers uniform in this ball around the truth
  double occlusion_distance = 0.04;  ///< m, in [0, 1]: unseen while the ball centre is this close to a paddle disk
  bool occlude_line_of_sight = false;  ///< also unseen when a paddle disk cuts the line camera -> ball
  FieldOfView field_of_view = FieldOfView::kNone;
  double fov_horizontal = 1.2;       ///< rad, in (0, pi): full angle (kRectangular)
  double fov_vertical = 0.9;         ///< rad, in (0, pi): full angle (kRectangular)
  double fov_cone = 1.0;             ///< rad, in (0, pi): full cone angle (kCone)
  /// The camera pose when expose() is given none (a fixed camera). Camera z: optical axis.
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  std::uint64_t seed = 1;
  /// The camera's own clock (docs/runtime.md, "Clocks"): it stamps its frames with
  /// t_camera = (t - clock_offset) / (1 + clock_drift), t the simulator's time.
  double clock_offset = 0.0;  ///< s, in [-1e6, 1e6]
  double clock_drift = 0.0;   ///< in [-0.01, 0.01] (1e-4: 100 ppm)

  /// Throws std::invalid_argument "CameraOptions.<field> = <value>: expected ...".
  void validate() const;

  /// Stationary fraction of frames lost to bursts: p / (p + 1/L).
  double burst_fraction() const;
  /// Stationary fraction of frames dropped (bursts and independent drops), before geometry.
  double drop_fraction() const;
};

/// Why an exposure gave (or did not give) a frame: a fate, not a status. A dropped,
/// occluded or out-of-view frame is a normal camera event, not a failure, so the codes
/// carry no sign convention (not a status enum: no usable / is_failure). delivered(f):
/// the estimator gets the frame.
enum class FrameFate : int {
  kSeen = 0,
  kOutlier = 1,       ///< delivered, but an outlier (ground truth, for tests)
  kDropped = 2,       ///< independent drop
  kBurst = 3,         ///< lost in a burst of drops
  kOccluded = 4,      ///< within occlusion_distance of a paddle disk, or behind one
  kOutOfView = 5,     ///< outside the field of view
  kInvalidInput = 6,  ///< non-finite ball position, pose or time, or a time not after the last exposure
};
JUGGLER_ENUM_NAMES(FrameFate,
    JUGGLER_STATUS_ROW(kSeen, "seen"),
    JUGGLER_STATUS_ROW(kOutlier, "outlier: delivered, but far from the truth"),
    JUGGLER_STATUS_ROW(kDropped, "dropped"),
    JUGGLER_STATUS_ROW(kBurst, "dropped in a burst"),
    JUGGLER_STATUS_ROW(kOccluded, "occluded: near or behind a paddle"),
    JUGGLER_STATUS_ROW(kOutOfView, "out of view: outside the field of view"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: non-finite position, pose or time, or time not increasing"));
/// The frame reaches the estimator (seen or outlier): what Camera::expose returns.
constexpr bool delivered(FrameFate f) { return f == FrameFate::kSeen || f == FrameFate::kOutlier; }

/// One camera frame.
struct CameraFrame {
  double t_exposure = 0.0;   ///< s
  double t_delivery = 0.0;   ///< s, t_exposure + latency
  Vec3 world_p = Vec3::Zero();           ///< measured ball centre, m
  Mat3 covariance = Mat3::Identity();    ///< of world_p, world frame, m^2 (the camera's model of its noise)
  bool outlier = false;      ///< ground truth, for tests only
  FrameFate fate = FrameFate::kSeen;
  std::int64_t index = -1;   ///< exposure count since construction / reset (0-based)
};

/// Counts of exposure fates since construction or reset().
struct CameraCounters {
  long exposures = 0, seen = 0, outliers = 0, dropped = 0, burst = 0, occluded = 0, out_of_view = 0, invalid = 0;
};

class Camera {
 public:
  /// Validates the options (throws std::invalid_argument naming the field).
  explicit Camera(const CameraOptions& options = CameraOptions());

  const CameraOptions& options() const { return options_; }
  double period() const { return period_; }
  /// The first exposure time at or after t (first_exposure + k / frame_rate, k >= 0;
  /// times within 1e-9 period of a grid point count as on it). NaN for a non-finite t.
  double next_exposure_time(double t) const;

  /// One exposure at time t (an exposure time, see next_exposure_time; the camera stamps
  /// the time it is given) of the true ball centre world_p_ball, with n_disks paddle disks
  /// (disks may be null when n_disks == 0) and the camera pose world_T_camera (null: the
  /// fixed pose of the options). Fills `out` (out.fate says what happened) and returns
  /// true when a frame is delivered (seen or outlier). Times must increase from call to
  /// call. No allocation, no throw.
  bool expose(double t, const Vec3& world_p_ball, const PaddleDisk* disks, int n_disks,
              const Eigen::Isometry3d* world_T_camera, CameraFrame& out);

  /// Restarts the random stream (and the burst chain and counters) from `seed`.
  void reset(std::uint64_t seed);
  const CameraCounters& counters() const { return counters_; }

  /// Distance from point p to a disk (0 on it); exposed for tests.
  static double distance_to_disk(const Vec3& p, const PaddleDisk& disk);

 private:
  double uniform();  // in (0, 1), 53 random bits
  void normals(double* out, int n);  // n even, Box-Muller

  CameraOptions options_;
  double period_ = 0.005;
  Mat3 camera_covariance_ = Mat3::Identity();  // diag(sigma^2)
  std::mt19937_64 engine_;
  bool in_burst_ = false;
  bool has_last_ = false;
  double last_t_ = 0.0;
  std::int64_t index_ = 0;
  CameraCounters counters_;
};

}  // namespace juggler::sim
