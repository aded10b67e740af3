// The SE(3) minimum-acceleration planner in the juggler Python module (docs/python.md):
// one segment (planning/min_accel_segment.h) and a paddle trajectory of segments
// (planning/paddle_trajectory.h), planned and sampled, one time or many (NumPy arrays).
// World frame: positions m, velocities m/s, rotations world_R_paddle (3x3), angular
// velocities spatial (world frame) rad/s; times s.
#include "bindings.h"

#include <juggler/planning/paddle_trajectory.h>

namespace juggler::python {
namespace {

using planning::MinAccelSegment;
using planning::MotionSample;
using planning::MotionState;
using planning::PaddleTrajectory;
using planning::PlanStatus;
using planning::SegmentOptions;
using planning::SegmentResult;

/// Sample `f` (a segment or trajectory) at every time of `t`: a dict of arrays
/// (status (n,) int, position (n, 3), rotation (n, 3, 3), linear_velocity, angular_velocity,
/// linear_acceleration, angular_acceleration (n, 3)).
template <typename F>
py::dict sample_many(const F& f, const py::array_t<double, py::array::c_style | py::array::forcecast>& t) {
  if (t.ndim() != 1) throw std::invalid_argument("sample_many t: expected a 1-D array of times (s)");
  const py::ssize_t n = t.shape(0);
  py::array_t<int> status(n);
  py::array_t<double> p({n, py::ssize_t(3)}), v({n, py::ssize_t(3)}), w({n, py::ssize_t(3)}),
      a({n, py::ssize_t(3)}), al({n, py::ssize_t(3)}), R({n, py::ssize_t(3), py::ssize_t(3)});
  auto sv = status.mutable_unchecked<1>();
  auto pv = p.mutable_unchecked<2>(), vv = v.mutable_unchecked<2>(), wv = w.mutable_unchecked<2>(),
       av = a.mutable_unchecked<2>(), alv = al.mutable_unchecked<2>();
  auto Rv = R.mutable_unchecked<3>();
  const double* tp = t.data();
  {
    py::gil_scoped_release nogil;
    MotionSample s;
    for (py::ssize_t i = 0; i < n; ++i) {
      sv(i) = static_cast<int>(f.sample(tp[i], s));
      for (int j = 0; j < 3; ++j) {
        pv(i, j) = s.position[j];
        vv(i, j) = s.linear_velocity[j];
        wv(i, j) = s.angular_velocity[j];
        av(i, j) = s.linear_acceleration[j];
        alv(i, j) = s.angular_acceleration[j];
        for (int k = 0; k < 3; ++k) Rv(i, j, k) = s.rotation(j, k);
      }
    }
  }
  py::dict d;
  d["status"] = status;
  d["position"] = p;
  d["rotation"] = R;
  d["linear_velocity"] = v;
  d["angular_velocity"] = w;
  d["linear_acceleration"] = a;
  d["angular_acceleration"] = al;
  return d;
}

template <typename F>
py::tuple sample_one(const F& f, double t) {
  MotionSample s;
  const PlanStatus st = f.sample(t, s);
  return py::make_tuple(st, s);
}

}  // namespace

void bind_planning(py::module_& m) {
  status_enum(m, "PlanStatus", "Outcome of planning or sampling a paddle motion (juggler::planning::PlanStatus).",
              planning::kPlanStatusNames);
  py::enum_<planning::SegmentKind>(m, "SegmentKind",
                                   "closed_form: rotation about one fixed axis; general: the Riemannian cubic's "
                                   "boundary value problem.")
      .value("none", planning::SegmentKind::kNone)
      .value("closed_form", planning::SegmentKind::kClosedForm)
      .value("general", planning::SegmentKind::kGeneral);

  py::class_<MotionState>(m, "MotionState",
                          "Pose and twist of a paddle at a segment end, world frame: position (m), rotation "
                          "world_R_paddle (3x3), linear_velocity (m/s), angular_velocity (rad/s, spatial: "
                          "dR/dt = [w]x R).")
      .def(py::init([](const Vec3& p, const Mat3& R, const Vec3& v, const Vec3& w) {
             return MotionState{p, R, v, w};
           }),
           py::arg("position") = Vec3::Zero(), py::arg("rotation") = Mat3::Identity(),
           py::arg("linear_velocity") = Vec3::Zero(), py::arg("angular_velocity") = Vec3::Zero())
      .def_readwrite("position", &MotionState::position, "m")
      .def_readwrite("rotation", &MotionState::rotation, "world_R_paddle")
      .def_readwrite("linear_velocity", &MotionState::linear_velocity, "m/s, world")
      .def_readwrite("angular_velocity", &MotionState::angular_velocity, "rad/s, world (spatial)");

  py::class_<MotionSample>(m, "MotionSample", "A trajectory sample, world frame (see MotionState).")
      .def_readonly("position", &MotionSample::position, "m")
      .def_readonly("rotation", &MotionSample::rotation, "world_R_paddle")
      .def_property_readonly("orientation",
                             [](const MotionSample& s) {
                               return Eigen::Vector4d(s.orientation.w(), s.orientation.x(), s.orientation.y(),
                                                      s.orientation.z());
                             },
                             "unit quaternion (w, x, y, z) of rotation")
      .def_readonly("linear_velocity", &MotionSample::linear_velocity, "m/s")
      .def_readonly("angular_velocity", &MotionSample::angular_velocity, "rad/s, spatial")
      .def_readonly("linear_acceleration", &MotionSample::linear_acceleration, "m/s^2")
      .def_readonly("angular_acceleration", &MotionSample::angular_acceleration,
                    "rad/s^2, d/dt of the spatial angular velocity")
      .def_readonly("body_angular_velocity", &MotionSample::body_angular_velocity, "rad/s, R^T w")
      .def_readonly("body_angular_acceleration", &MotionSample::body_angular_acceleration, "rad/s^2");

  py::class_<SegmentOptions>(m, "SegmentOptions", "Options of MinAccelSegment.plan.")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_readwrite("orthonormal_tolerance", &SegmentOptions::orthonormal_tolerance,
                     "largest |R^T R - I| entry accepted, [0, 1e-3]")
      .def_readwrite("collinear_tolerance", &SegmentOptions::collinear_tolerance, "closed-form test, [0, 1e-6]")
      .def_readwrite("force_general", &SegmentOptions::force_general,
                     "solve the boundary value problem even when the closed form applies")
      .def("validate", &SegmentOptions::validate, "Raises ValueError naming the bad field.");

  py::class_<SegmentResult>(m, "SegmentResult", "Outcome of MinAccelSegment.plan.")
      .def_readonly("status", &SegmentResult::status, "PlanStatus of the plan")
      .def_readonly("kind", &SegmentResult::kind, "SegmentKind: closed form or the general (rotating) solve")
      .def_readonly("iterations", &SegmentResult::iterations, "accurate-integrator residual evaluations (0: closed form)")
      .def_readonly("steps", &SegmentResult::steps, "integrator steps (0: closed form)")
      .def_readonly("residual", &SegmentResult::residual, "rad, boundary residual of the rotation")
      .def_readonly("cost", &SegmentResult::cost,
                    "integral |p''|^2 + |w'|^2 dt (m^2/s^3 + rad^2/s^3)")
      .def_readonly("solve_time_s", &SegmentResult::solve_time_s, "s");

  py::class_<MinAccelSegment>(m, "MinAccelSegment",
                              "Minimum-acceleration motion in SE(3) on [0, T] between two MotionStates (docs/"
                              "model.md section 5): a cubic Hermite translation and a Riemannian-cubic rotation. "
                              "Segment time t in [0, T] (s).")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def(
          "plan",
          [](MinAccelSegment& s, const MotionState& a, const MotionState& b, double T, const SegmentOptions& o) {
            o.validate();
            py::gil_scoped_release nogil;
            return s.plan(a, b, T, o);
          },
          py::arg("start"), py::arg("goal"), py::arg("duration"), py::arg_v("options", SegmentOptions(), "SegmentOptions()"),
          "Plan from start (t = 0) to goal (t = duration, s). Bad data gives a status; ValueError on bad "
          "options. Releases the GIL.")
      .def("sample", &sample_one<MinAccelSegment>, py::arg("t"),
           "(PlanStatus, MotionSample) at segment time t (s); outside [0, T] clamped (time_clamped).")
      .def("sample_many", &sample_many<MinAccelSegment>, py::arg("t"),
           "Sample at every time of t (s): dict of arrays status (n,) (PlanStatus values), position (n, 3), "
           "rotation (n, 3, 3), linear_velocity, angular_velocity, linear_acceleration, angular_acceleration "
           "(n, 3). Releases the GIL.")
      .def_property_readonly("valid", &MinAccelSegment::valid, "a plan succeeded (the segment can be sampled)")
      .def_property_readonly("kind", &MinAccelSegment::kind, "SegmentKind of the plan")
      .def_property_readonly("duration", &MinAccelSegment::duration, "s")
      .def_property_readonly("cost", &MinAccelSegment::cost, "integral of the squared acceleration (translation + rotation)")
      .def_property_readonly("translation_cost", &MinAccelSegment::translation_cost, "m^2/s^3")
      .def_property_readonly("rotation_cost", &MinAccelSegment::rotation_cost, "rad^2/s^3")
      .def_property_readonly("start", &MinAccelSegment::start, "MotionState at the segment's start")
      .def_property_readonly("end", &MinAccelSegment::end, "MotionState at the segment's end");

  py::class_<PaddleTrajectory>(m, "PaddleTrajectory",
                               "Piecewise minimum-acceleration trajectory of one paddle in absolute time (s): "
                               "segments appended end to end, pose and twist continuous.")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def(
          "reset",
          [](PaddleTrajectory& tr, double t0, const MotionState& s, double tol) { return tr.reset(t0, s, tol); },
          py::arg("start_time"), py::arg("state"), py::arg("orthonormal_tolerance") = 1e-9,
          "Clear the segments; start at start_time (s) in state. Returns a PlanStatus.")
      .def(
          "append",
          [](PaddleTrajectory& tr, const MotionState& goal, double T, const SegmentOptions& o) {
            o.validate();
            py::gil_scoped_release nogil;
            return tr.append(goal, T, o);
          },
          py::arg("goal"), py::arg("duration"), py::arg_v("options", SegmentOptions(), "SegmentOptions()"),
          "Plan a segment from the end state to goal over duration (s). On failure nothing is appended.")
      .def("sample", &sample_one<PaddleTrajectory>, py::arg("t"),
           "(PlanStatus, MotionSample) at absolute time t (s); outside [start_time, end_time] clamped.")
      .def("sample_many", &sample_many<PaddleTrajectory>, py::arg("t"),
           "As MinAccelSegment.sample_many, absolute times. Releases the GIL.")
      .def_property_readonly("start_time", &PaddleTrajectory::start_time, "s")
      .def_property_readonly("end_time", &PaddleTrajectory::end_time, "s")
      .def_property_readonly("end_state", &PaddleTrajectory::end_state, "MotionState at the end of the last segment")
      .def("__len__", &PaddleTrajectory::size)
      .def("cost", &PaddleTrajectory::cost, "The sum of the segments' costs (integral of the squared acceleration).");
}

}  // namespace juggler::python
