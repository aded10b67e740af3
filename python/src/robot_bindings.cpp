// The robot in the juggler Python module (docs/python.md): a URDF loaded into the
// compiled kinematics (robot/robot_model.h), forward kinematics and frame Jacobians with
// NumPy arrays. Frames are the URDF links; poses are in the URDF root frame ("world" of
// the model), 4x4 homogeneous matrices (m); Jacobians are geometric, world frame, rows
// (v; w). CLIK (robot/clik.h): steps and solves on a loaded robot, targets in the root
// frame. The juggling robot is built by the scenarios (sim_bindings.cpp).
#include "bindings.h"

#include <optional>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <juggler/robot/clik.h>
#include <juggler/robot/juggling_robot.h>  // attach_frame
#include <juggler/robot/robot_model.h>
#include <juggler/robot/urdf_loader.h>

namespace juggler::python {
namespace {

using robot::MatX;
using robot::VecX;

/// A rotation matrix: finite, orthonormal with det +1 to 1e-9 (2R, -R and 0 are not).
bool is_rotation(const Mat3& R) {
  return R.allFinite() && (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() <= 1e-9 &&
         std::abs(R.determinant() - 1.0) <= 3e-9;
}

/// Three finite numbers, or ValueError naming the argument.
Vec3 finite_vec3(const Vec3& v, const std::string& what, const char* unit) {
  if (!v.allFinite()) throw std::invalid_argument(what + ": expected 3 finite numbers (" + unit + ")");
  return v;
}

/// A 4x4 homogeneous matrix as an isometry, checked (finite, rotation block orthonormal
/// with det +1 to 1e-9, last row 0 0 0 1).
robot::Iso3 iso_of(const Eigen::Matrix4d& T, const char* what) {
  const Mat3 R = T.topLeftCorner<3, 3>();
  const bool ok = T.allFinite() && is_rotation(R) && T.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 0.0);
  if (!ok)
    throw std::invalid_argument(std::string(what) +
                                ": expected a finite 4x4 homogeneous transform (rotation block orthonormal, "
                                "det +1; last row 0 0 0 1)");
  robot::Iso3 iso = robot::Iso3::Identity();
  iso.linear() = R;
  iso.translation() = T.topRightCorner<3, 1>();
  return iso;
}

robot::UrdfLoadOptions load_options(bool strict) {
  robot::UrdfLoadOptions o;
  o.strict = strict;
  return o;
}

/// A model and its kinematics workspace (one per Python object: not thread-safe).
class Robot {
 public:
  explicit Robot(const robot::RobotDescription& d)
      : description_(d), model_(std::make_shared<robot::RobotModel>(d)), data_(*model_) {}

  const std::string& name() const { return description_.name; }
  const robot::RobotModel& model() const { return *model_; }
  std::shared_ptr<const robot::RobotModel> model_ptr() const { return model_; }
  /// A copy of this robot with the fixed frame `name` on `link` at link_T_frame.
  Robot with_frame(const std::string& name, const std::string& link, const Eigen::Matrix4d& T) const {
    robot::RobotDescription d = description_;
    robot::attach_frame(d, name, link, iso_of(T, "Robot.with_frame link_T_frame"));
    return Robot(d);
  }

  std::vector<std::string> joint_names() const {
    std::vector<std::string> n;
    for (const auto& j : model_->joints()) n.push_back(j.name);
    return n;
  }
  std::vector<std::string> frame_names() const {
    std::vector<std::string> n;
    for (const auto& f : model_->frames()) n.push_back(f.name);
    return n;
  }

  Eigen::Matrix4d forward_kinematics(const VecX& q, const std::string& frame) {
    const int f = model_->require_frame(frame);
    run_fk(q);
    return data_.world_T_frame[static_cast<std::size_t>(f)].matrix();
  }

  MatX jacobian(const VecX& q, const std::string& frame, const std::optional<Vec3>& point, bool fold_mimic) {
    const int f = model_->require_frame(frame);
    run_fk(q);
    const robot::Iso3& T = data_.world_T_frame[static_cast<std::size_t>(f)];
    const Vec3 p =
        !point ? Vec3(T.translation()) : Vec3(T * finite_vec3(*point, "Robot.jacobian point", "m"));
    MatX J = MatX::Zero(6, model_->nq());
    robot::frame_jacobian(*model_, data_, model_->chain_to(f), p, J);
    if (fold_mimic) robot::fold_mimic_columns(*model_, J);
    return J;
  }

 private:
  void run_fk(const VecX& q) {
    if (q.size() != model_->nq())
      throw std::invalid_argument("Robot q has " + std::to_string(q.size()) + " entries: expected nq = " +
                                  std::to_string(model_->nq()) + " (rad or m, joint order of joint_names)");
    for (int i = 0; i < q.size(); ++i)
      if (!std::isfinite(q[i]))
        throw std::invalid_argument("Robot q[" + std::to_string(i) + "] = " + std::to_string(q[i]) +
                                    ": expected finite joint positions");
    robot::forward_kinematics(*model_, data_, q);
  }

  robot::RobotDescription description_;
  std::shared_ptr<const robot::RobotModel> model_;
  robot::KinematicsData data_;
};


robot::PoseTarget pose_target(const Vec3& p, const Mat3& R, const Vec3& v, const Vec3& w) {
  if (!is_rotation(R))
    throw std::invalid_argument("PoseTarget rotation: expected a rotation matrix (finite, orthonormal, det +1 "
                                "to 1e-9)");
  finite_vec3(p, "PoseTarget position", "m");
  finite_vec3(v, "PoseTarget velocity", "m/s");
  finite_vec3(w, "PoseTarget angular_velocity", "rad/s");
  robot::PoseTarget t;
  t.world_p = p;
  t.world_q = Quat(R);
  t.world_v = v;
  t.world_w = w;
  return t;
}

/// CLIK on a Robot's model (shared: the Robot may go away), with its own workspace.
class PyClik {
 public:
  PyClik(const Robot& r, const std::vector<std::string>& end_effectors, const std::string& gaze_frame,
         const Vec3& gaze_axis, const robot::ClikOptions& options)
      : clik_(r.model_ptr(), robot::ClikFrames{end_effectors, gaze_frame, gaze_axis}, options),
        q_next_(r.model().nq()) {}

  robot::ClikResult step(const VecX& q, const std::vector<robot::PoseTarget>& targets, const py::object& gaze,
                         VecX& q_next) {
    check_count(targets);
    const robot::GazeTarget g = gaze_of(gaze);
    robot::ClikResult res;
    if (q.size() != clik_.model().nq()) {  // refused before anything of the object changes
      res.status = robot::ClikStatus::kInvalidInput;
      q_next = q;
      return res;
    }
    {
      py::gil_scoped_release nogil;
      res = clik_.step(q, targets.data(), g, q_next_);
    }
    q_next = q_next_;
    return res;
  }
  robot::ClikResult solve(VecX& q, const std::vector<robot::PoseTarget>& targets, const py::object& gaze,
                          int max_steps, double ptol, double otol) {
    check_count(targets);
    if (q.size() != clik_.model().nq())
      throw std::invalid_argument("Clik.solve q has " + std::to_string(q.size()) + " entries: expected nq = " +
                                  std::to_string(clik_.model().nq()));
    if (max_steps < 1 || max_steps > robot::kMaxClikSolveSteps)
      throw std::invalid_argument("Clik.solve max_steps = " + std::to_string(max_steps) + ": expected [1, " +
                                  std::to_string(robot::kMaxClikSolveSteps) + "] (docs/bad_input.md)");
    if (!(ptol >= 0.0) || !(otol >= 0.0))
      throw std::invalid_argument("Clik.solve position_tol = " + std::to_string(ptol) + ", orientation_tol = " +
                                  std::to_string(otol) + ": expected numbers >= 0 (m, rad)");
    const robot::GazeTarget g = gaze_of(gaze);
    py::gil_scoped_release nogil;
    return clik_.solve(q, targets.data(), g, max_steps, ptol, otol);
  }
  const robot::Clik& clik() const { return clik_; }

 private:
  void check_count(const std::vector<robot::PoseTarget>& t) const {
    if (static_cast<int>(t.size()) != clik_.num_end_effectors())
      throw std::invalid_argument("Clik targets has " + std::to_string(t.size()) + " entries: expected one per end "
                                  "effector (" + std::to_string(clik_.num_end_effectors()) + ")");
  }
  static robot::GazeTarget gaze_of(const py::object& gaze) {
    robot::GazeTarget g;
    if (gaze.is_none()) return g;
    g.active = true;
    g.world_p = finite_vec3(gaze.cast<Vec3>(), "Clik gaze", "m");
    return g;
  }
  robot::Clik clik_;
  VecX q_next_;
};

}  // namespace

void bind_robot(py::module_& m) {
  py::class_<Robot>(m, "Robot",
                    "A URDF's kinematic tree (robot/robot_model.h). Frames are the URDF links, poses in the URDF "
                    "root frame, 4x4 homogeneous matrices (m). Joint positions q in rad (revolute) or m "
                    "(prismatic), ordered as joint_names. Not thread-safe: one object per thread.")
      .def_static(
          "from_urdf_file",
          [](const std::string& path, bool strict) { return Robot(robot::load_urdf_file(path, load_options(strict))); },
          py::arg("path"), py::arg("strict") = true,
          "Load a URDF file (a regular file of at most 4 MiB). RuntimeError with the loader's message on a broken "
          "file. strict=False accepts an inertia that breaks the triangle inequality and reads a zero velocity or "
          "effort limit as none (pr2.urdf, romeo.urdf; docs/bad_input.md).")
      .def_static(
          "from_urdf_string",
          [](const std::string& xml, bool strict) { return Robot(robot::load_urdf_string(xml, load_options(strict))); },
          py::arg("xml"), py::arg("strict") = true, "Load URDF text. RuntimeError with the loader's message.")
      .def_property_readonly("name", &Robot::name, "<robot name=...>")
      .def_property_readonly("nq", [](const Robot& r) { return r.model().nq(); }, "number of movable joints")
      .def_property_readonly("joint_names", &Robot::joint_names, "movable joints, q order")
      .def_property_readonly("frame_names", &Robot::frame_names, "the frames (URDF links), root first")
      .def_property_readonly("root_name", [](const Robot& r) { return r.model().root_name(); }, "the URDF's root link")
      .def_property_readonly("lower_limits", [](const Robot& r) { return VecX(r.model().lower_limits()); },
                             "rad or m (-inf where none)")
      .def_property_readonly("upper_limits", [](const Robot& r) { return VecX(r.model().upper_limits()); },
                             "rad or m (+inf where none)")
      .def_property_readonly("velocity_limits", [](const Robot& r) { return VecX(r.model().velocity_limits()); },
                             "rad/s or m/s (+inf where none)")
      .def("neutral_configuration", [](const Robot& r) { return r.model().neutral_configuration(); },
           "Mid-range of finite limits, 0 otherwise (mimic joints set from their masters).")
      .def("forward_kinematics", &Robot::forward_kinematics, py::arg("q"), py::arg("frame"),
           "root_T_frame (4x4, m) of the frame at joint positions q. ValueError on a wrong size, a non-finite "
           "entry or an unknown frame.")
      .def("jacobian", &Robot::jacobian, py::arg("q"), py::arg("frame"), py::arg("point") = py::none(),
           py::arg("fold_mimic") = true,
           "Geometric Jacobian (6 x nq, root frame, rows v then w) of a point fixed in the frame (point: "
           "frame coordinates, m; default its origin). fold_mimic: mimic joints' columns added to their "
           "masters'.")
      .def("with_frame", &Robot::with_frame, py::arg("name"), py::arg("link"), py::arg("link_T_frame"),
           "A new Robot with the fixed frame `name` attached to `link` at link_T_frame (4x4, m): a paddle on "
           "a hand without editing the URDF. ValueError for an unknown link, a taken name or a bad transform.");

  status_enum(m, "ClikStatus", "Outcome of a CLIK step (juggler::robot::ClikStatus).", robot::kClikStatusNames);
  py::class_<robot::ClikOptions>(m, "ClikOptions", "Options of CLIK (robot/clik.h, docs/model.md section 6).")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_readwrite("dt", &robot::ClikOptions::dt, "integration step, s, (0, 0.1]")
      .def_readwrite("gain_position", &robot::ClikOptions::gain_position, "K of the position rows, 1/s, (0, 2/dt)")
      .def_readwrite("gain_orientation", &robot::ClikOptions::gain_orientation, "1/s, (0, 4/dt)")
      .def_readwrite("damping", &robot::ClikOptions::damping, "lambda_max of the adaptive damping, >= 0")
      .def_readwrite("singular_threshold", &robot::ClikOptions::singular_threshold, "> 0")
      .def_readwrite("locked_joints", &robot::ClikOptions::locked_joints, "joint names given weight 0")
      .def_readwrite("joint_weights", &robot::ClikOptions::joint_weights, "[(joint, weight >= 0)]")
      .def_readwrite("null_space_gain", &robot::ClikOptions::null_space_gain, "mid-range gradient gain, 1/s")
      .def_readwrite("limit_buffer", &robot::ClikOptions::limit_buffer, "fraction of each range, [0, 0.5)")
      .def_readwrite("respect_velocity_limits", &robot::ClikOptions::respect_velocity_limits, "scale a step so that no joint exceeds its URDF velocity limit")
      .def_readwrite("respect_position_limits", &robot::ClikOptions::respect_position_limits, "Hard position limits: a step never takes a joint past its URDF limit (see the header).")
      .def_readwrite("max_saturations", &robot::ClikOptions::max_saturations, "[0, 32]")
      .def_readwrite("velocity_limit_fraction", &robot::ClikOptions::velocity_limit_fraction, "(0, 1]")
      .def_readwrite("gaze_gain", &robot::ClikOptions::gaze_gain, "1/s")
      .def("validate", &robot::ClikOptions::validate, "Raises ValueError naming the bad field.");
  py::class_<robot::PoseTarget>(m, "PoseTarget",
                                "Desired pose and twist of an end effector, root frame: position (m), rotation "
                                "root_R_frame (3x3), velocity (m/s), angular_velocity (rad/s).")
      .def(py::init(&pose_target), py::arg("position"), py::arg("rotation") = Mat3::Identity(),
           py::arg("velocity") = Vec3::Zero(), py::arg("angular_velocity") = Vec3::Zero())
      .def_readwrite("position", &robot::PoseTarget::world_p, "target position (m, root frame)")
      .def_property_readonly("rotation", [](const robot::PoseTarget& t) { return Mat3(t.world_q.toRotationMatrix()); }, "target rotation (3x3, root frame)")
      .def_readwrite("velocity", &robot::PoseTarget::world_v, "target linear velocity (m/s, feed-forward)")
      .def_readwrite("angular_velocity", &robot::PoseTarget::world_w, "target angular velocity (rad/s, feed-forward)");
  py::class_<robot::ClikResult>(m, "ClikResult", "Outcome of a CLIK step or solve; errors at the input q.")
      .def_readonly("status", &robot::ClikResult::status, "ClikStatus of the step")
      .def_readonly("iterations", &robot::ClikResult::iterations, "steps taken")
      .def_readonly("max_position_error", &robot::ClikResult::max_position_error, "m")
      .def_readonly("max_orientation_error", &robot::ClikResult::max_orientation_error, "rad")
      .def_readonly("gaze_error", &robot::ClikResult::gaze_error, "rad")
      .def_readonly("min_singular_value", &robot::ClikResult::min_singular_value, "of the weighted primary Jacobian")
      .def_readonly("damping", &robot::ClikResult::damping, "lambda used")
      .def_readonly("velocity_scale", &robot::ClikResult::velocity_scale, "< 1 when the limits kept the primary task from being met: the uniform scale applied (kVelocityLimited).")
      .def_readonly("saturated_joints", &robot::ClikResult::saturated_joints, "joints run at their bound with the task met by the others (> 0: saturated; not a degradation)")
      .def_readonly("time_us", &robot::ClikResult::time_us, "microseconds");
  py::class_<PyClik>(m, "Clik",
                     "Closed-loop inverse kinematics (robot/clik.h): qdot = W^1/2 Jw# (v_d + K e) + gaze + null "
                     "space, q_next = q + dt qdot, within the joint limits. Targets in the robot's root frame. Not "
                     "thread-safe: one per thread.")
      .def(py::init<const Robot&, const std::vector<std::string>&, const std::string&, const Vec3&,
                    const robot::ClikOptions&>(),
           py::arg("robot"), py::arg("end_effectors"), py::arg("gaze_frame") = "",
           py::arg("gaze_axis") = Vec3::UnitZ(), py::arg_v("options", robot::ClikOptions(), "ClikOptions()"),
           "end_effectors: 1..4 frame names; gaze_frame '' for none (gaze_axis: optical axis in that frame). "
           "ValueError on an unknown frame or joint, or bad options.")
      .def(
          "step",
          [](PyClik& c, const VecX& q, const std::vector<robot::PoseTarget>& targets, const std::optional<Vec3>& gaze) {
            VecX q_next;
            const robot::ClikResult r = c.step(q, targets, gaze ? py::cast(*gaze) : py::none(), q_next);
            return py::make_tuple(q_next, r);
          },
          py::arg("q"), py::arg("targets"), py::arg("gaze") = py::none(),
          "One step from q: returns (q_next, ClikResult). gaze: a point (m) the gaze frame looks at, or None. "
          "Bad q (wrong size, NaN) gives status invalid_input and q_next = q, the object unchanged; "
          "ValueError for a wrong number of targets or a non-finite gaze point. "
          "Releases the GIL.")
      .def(
          "solve",
          [](PyClik& c, VecX q, const std::vector<robot::PoseTarget>& targets, const std::optional<Vec3>& gaze,
             int max_steps, double ptol, double otol) {
            const robot::ClikResult r = c.solve(q, targets, gaze ? py::cast(*gaze) : py::none(), max_steps, ptol, otol);
            return py::make_tuple(q, r);
          },
          py::arg("q"), py::arg("targets"), py::arg("gaze") = py::none(), py::arg("max_steps") = 20000,
          py::arg("position_tol") = 1e-10, py::arg("orientation_tol") = 1e-10,
          "Repeated steps towards fixed targets until every error is below the tolerances (m, rad) or "
          "max_steps: returns (q, ClikResult) (iterations = steps; errors at the last step's input). "
          "ValueError for max_steps outside [1, 25000] or a NaN or negative tolerance. Releases the GIL.")
      .def_property_readonly("qdot", [](const PyClik& c) { return VecX(c.clik().qdot()); },
                             "joint velocity of the last step (rad/s or m/s)")
      .def_property_readonly("weights", [](const PyClik& c) { return VecX(c.clik().weights()); },
                             "joint weights (0 = locked)");
}

}  // namespace juggler::python
