// The robot in the juggler Python module (docs/python.md): a URDF loaded into the
// compiled kinematics (robot/robot_model.h), forward kinematics and frame Jacobians with
// NumPy arrays. Frames are the URDF links; poses are in the URDF root frame ("world" of
// the model), 4x4 homogeneous matrices (m); Jacobians are geometric, world frame, rows
// (v; w). CLIK and the juggling robot are not bound yet.
#include "bindings.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <juggler/robot/robot_model.h>
#include <juggler/robot/urdf_loader.h>

namespace juggler::python {
namespace {

using robot::MatX;
using robot::VecX;

/// A model and its kinematics workspace (one per Python object: not thread-safe).
class Robot {
 public:
  explicit Robot(const robot::RobotDescription& d)
      : name_(d.name), model_(std::make_unique<robot::RobotModel>(d)), data_(*model_) {}

  const std::string& name() const { return name_; }
  const robot::RobotModel& model() const { return *model_; }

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

  MatX jacobian(const VecX& q, const std::string& frame, const py::object& point, bool fold_mimic) {
    const int f = model_->require_frame(frame);
    run_fk(q);
    const robot::Iso3& T = data_.world_T_frame[static_cast<std::size_t>(f)];
    const Vec3 p = point.is_none() ? Vec3(T.translation()) : Vec3(T * point.cast<Vec3>());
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

  std::string name_;
  std::unique_ptr<robot::RobotModel> model_;
  robot::KinematicsData data_;
};

}  // namespace

void bind_robot(py::module_& m) {
  py::class_<Robot>(m, "Robot",
                    "A URDF's kinematic tree (robot/robot_model.h). Frames are the URDF links, poses in the URDF "
                    "root frame, 4x4 homogeneous matrices (m). Joint positions q in rad (revolute) or m "
                    "(prismatic), ordered as joint_names. Not thread-safe: one object per thread.")
      .def_static(
          "from_urdf_file", [](const std::string& path) { return Robot(robot::load_urdf_file(path)); },
          py::arg("path"), "Load a URDF file. RuntimeError with the loader's message on a broken file.")
      .def_static(
          "from_urdf_string", [](const std::string& xml) { return Robot(robot::load_urdf_string(xml)); },
          py::arg("xml"), "Load URDF text. RuntimeError with the loader's message.")
      .def_property_readonly("name", &Robot::name, "<robot name=...>")
      .def_property_readonly("nq", [](const Robot& r) { return r.model().nq(); }, "number of movable joints")
      .def_property_readonly("joint_names", &Robot::joint_names, "movable joints, q order")
      .def_property_readonly("frame_names", &Robot::frame_names, "the frames (URDF links), root first")
      .def_property_readonly("root_name", [](const Robot& r) { return r.model().root_name(); })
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
           "masters'.");
}

}  // namespace juggler::python
