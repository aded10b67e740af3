#pragma once
// The case-study-like two-paddle schedule shared by tests/test_clik.cpp and
// benchmarks/bench_clik.cpp: four impacts, alternating paddles (a case-3-like reach of
// 0.43 m in 0.3 s, the first impact of case 1, two more), each paddle going rest ->
// impact pose and velocity -> rest (docs/model.md section 4), every segment planned by the
// library's planner (planning::MinAccelSegment; zero angular velocity at both ends, so
// the closed form: cubic Hermite position, fixed-axis cubic angle).
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include <juggler/planning/min_accel_segment.h>
#include <juggler/robot/clik.h>

namespace juggler::test {

struct PaddleState {
  Vec3 p;
  Quat q;
  Vec3 v;
};

inline Quat paddle_orientation(double theta, double phi) {  // R_Y(theta) R_X(phi) (docs/model.md section 3)
  return Quat(Eigen::AngleAxisd(theta, Vec3::UnitY()) * Eigen::AngleAxisd(phi, Vec3::UnitX()));
}
inline Quat orientation_from_normal(const Vec3& n) {
  return paddle_orientation(std::atan2(n.x(), n.z()), -std::asin(n.y()));
}

struct ScheduledImpact {
  double t;
  int paddle;
  PaddleState state;
};

class PaddleSchedule {
 public:
  std::vector<ScheduledImpact> impacts;
  std::array<PaddleState, 2> rest;
  double t_end = 0;

  PaddleSchedule() {
    rest[0] = {Vec3(0, 0, -0.1), Quat::Identity(), Vec3::Zero()};
    rest[1] = {Vec3(0.7, 0, -0.1), Quat::Identity(), Vec3::Zero()};
    // A: right, case-3-like reach (0.43 m in 0.3 s), normal tilted 55 deg towards +x.
    impacts.push_back({0.3, 0, {Vec3(0.12, -0.11, 0.30), paddle_orientation(0.96, 0.1), Vec3(0.4, -0.1, 1.2)}});
    // B: left, the first impact of case 1 (surface at p_ball - 0.02 n).
    const Vec3 n = Vec3(-0.49931, 0.049995, 0.86498).normalized();
    impacts.push_back({0.8, 1, {Vec3(0.726889, -0.057805, -0.014904) - 0.02 * n, orientation_from_normal(n),
                                Vec3(-0.187957, -0.013123, 0.189537)}});
    // C: right, 0.45 s.  D: left, normal 60 deg towards -x, 0.6 s.
    impacts.push_back({1.25, 0, {Vec3(-0.05, -0.06, 0.15), paddle_orientation(0.6, -0.05), Vec3(0.2, 0.05, 0.8)}});
    impacts.push_back({1.85, 1, {Vec3(0.62, -0.1, 0.25), paddle_orientation(-1.05, 0.1), Vec3(-0.5, -0.1, 1.5)}});
    // The hitter goes rest -> impact; after the impact it returns to rest while the other
    // paddle goes to its impact.
    double t_prev = 0.0;
    int hitter_prev = -1;
    for (std::size_t i = 0; i < impacts.size(); ++i) {
      const ScheduledImpact& im = impacts[i];
      add(im.paddle, t_prev, im.t - t_prev, rest[static_cast<std::size_t>(im.paddle)], im.state);
      if (hitter_prev >= 0 && hitter_prev != im.paddle)
        add(hitter_prev, t_prev, im.t - t_prev, impacts[i - 1].state, rest[static_cast<std::size_t>(hitter_prev)]);
      t_prev = im.t;
      hitter_prev = im.paddle;
    }
    add(hitter_prev, t_prev, 0.3, impacts.back().state, rest[static_cast<std::size_t>(hitter_prev)]);
    t_end = t_prev + 0.3;
  }

  /// The pose target of a paddle at time t (its rest pose outside its segments), and
  /// optionally the linear acceleration.
  robot::PoseTarget sample(int paddle, double t, Vec3* accel = nullptr) const {
    robot::PoseTarget out;
    for (const Piece& s : pieces_[static_cast<std::size_t>(paddle)]) {
      if (t < s.t0 || t > s.t0 + s.T) continue;
      planning::MotionSample m;
      s.segment.sample(t - s.t0, m);
      out.world_p = m.position;
      out.world_q = m.orientation;
      out.world_v = m.linear_velocity;
      out.world_w = m.angular_velocity;
      if (accel) *accel = m.linear_acceleration;
      return out;
    }
    if (accel) accel->setZero();
    out.world_p = rest[static_cast<std::size_t>(paddle)].p;
    return out;
  }
  std::array<robot::PoseTarget, 2> sample(double t) const { return {sample(0, t), sample(1, t)}; }

  /// Every segment was planned (closed form) without error.
  bool planned() const { return planned_; }

 private:
  struct Piece {
    double t0, T;
    planning::MinAccelSegment segment;
  };
  void add(int paddle, double t0, double T, const PaddleState& a, const PaddleState& b) {
    auto state = [](const PaddleState& s) {
      planning::MotionState m;
      m.position = s.p;
      m.rotation = s.q.toRotationMatrix();
      m.linear_velocity = s.v;
      return m;
    };
    Piece piece{t0, T, planning::MinAccelSegment()};
    planned_ = planned_ && piece.segment.plan(state(a), state(b), T).status == planning::PlanStatus::kOk;
    pieces_[static_cast<std::size_t>(paddle)].push_back(piece);
  }
  std::array<std::vector<Piece>, 2> pieces_;
  bool planned_ = true;
};

}  // namespace juggler::test
