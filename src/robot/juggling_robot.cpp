// A juggling robot for any URDF (see include/juggler/robot/juggling_robot.h).
#include "juggler/robot/juggling_robot.h"

#include <kdl/frames.hpp>
#include <kdl/segment.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "juggler/core/validate.h"

namespace juggler::robot {

namespace {

KDL::Frame to_kdl(const Iso3& T) {
  KDL::Frame f;
  for (int i = 0; i < 3; ++i) {
    f.p(i) = T.translation()[i];
    for (int j = 0; j < 3; ++j) f.M(i, j) = T.linear()(i, j);
  }
  return f;
}

bool is_identity(const Iso3& T) {
  return T.translation().norm() == 0.0 && (T.linear() - Mat3::Identity()).norm() == 0.0;
}

RobotDescription load_part(const RobotPart& part, std::size_t index) {
  try {
    UrdfLoadOptions options;
    options.strict = part.strict_urdf;
    return part.urdf_path.empty() ? load_urdf_string(part.urdf_xml, options) : load_urdf_file(part.urdf_path, options);
  } catch (const std::exception& e) {
    throw std::runtime_error("robot part " + std::to_string(index) + " (" +
                             (part.urdf_path.empty() ? std::string("URDF text") : part.urdf_path) + "): " + e.what());
  }
}

// Copies the subtree below `from` of `src` under `hook` of `dst`, names prefixed; an
// explicit stack (no recursion per link).
void copy_subtree(const KDL::Tree& src, const std::string& from, KDL::Tree& dst, const std::string& hook,
                  const std::string& prefix) {
  struct Item { KDL::SegmentMap::const_iterator it; std::string parent; };
  std::vector<Item> stack;
  const auto root = src.getSegment(from);
  const auto& children = GetTreeElementChildren(root->second);
  for (auto c = children.rbegin(); c != children.rend(); ++c) stack.push_back({*c, hook});
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const KDL::Segment& s = GetTreeElementSegment(item.it->second);
    const KDL::Joint& j = s.getJoint();
    const std::string name = prefix + item.it->first;
    KDL::Joint joint = j.getType() == KDL::Joint::Fixed
                           ? KDL::Joint(prefix + j.getName(), KDL::Joint::Fixed)
                           : KDL::Joint(prefix + j.getName(), j.JointOrigin(), j.JointAxis(), j.getType());
    // The loader makes joints with scale 1 and offset 0 (urdf_loader.cpp), which this
    // constructor keeps; the segment takes its frame to the tip at q = 0.
    const KDL::Segment copy(name, joint, s.getFrameToTip(), s.getInertia());
    if (!dst.addSegment(copy, item.parent))
      throw std::runtime_error("assemble_robot: link name '" + name + "' appears twice (give the parts prefixes)");
    const auto& ch = GetTreeElementChildren(item.it->second);
    for (auto c = ch.rbegin(); c != ch.rend(); ++c) stack.push_back({*c, name});
  }
}

}  // namespace

RobotDescription assemble_robot(const std::vector<RobotPart>& parts, const std::string& world_name) {
  if (parts.empty()) throw std::invalid_argument("assemble_robot: no robot part given");
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (parts[i].urdf_path.empty() && parts[i].urdf_xml.empty())
      throw std::invalid_argument("assemble_robot: part " + std::to_string(i) + " has neither a file nor URDF text");
  if (parts.size() == 1 && parts[0].prefix.empty() && is_identity(parts[0].world_T_root)) return load_part(parts[0], 0);

  RobotDescription out;
  out.name = "assembly";
  out.tree = KDL::Tree(world_name);
  out.root_link = world_name;
  std::vector<JointInfo> joints;
  std::vector<std::string> masters;  // per joint: the name of its mimic master, or ""
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const RobotPart& part = parts[i];
    if (!part.world_T_root.matrix().allFinite())
      throw std::invalid_argument("assemble_robot: part " + std::to_string(i) + " has a non-finite world_T_root");
    const RobotDescription d = load_part(part, i);
    const std::string root = part.prefix + d.root_link;
    if (out.tree.getSegment(root) != out.tree.getSegments().end())
      throw std::runtime_error("assemble_robot: link name '" + root + "' appears twice (give the parts prefixes)");
    out.tree.addSegment(KDL::Segment(root, KDL::Joint(root + "_mount", KDL::Joint::Fixed), to_kdl(part.world_T_root),
                                     d.root_inertia),
                        world_name);
    copy_subtree(d.tree, d.tree.getRootSegment()->first, out.tree, root, part.prefix);
    for (JointInfo j : d.joints) {
      if (j.mimic_of >= 0) masters.push_back(part.prefix + d.joints[static_cast<std::size_t>(j.mimic_of)].name);
      else masters.emplace_back();
      j.name = part.prefix + j.name;
      j.child_link = part.prefix + j.child_link;
      j.parent_link = part.prefix + j.parent_link;
      joints.push_back(j);
    }
    for (const auto& f : d.fixed_joints) out.fixed_joints.push_back(part.prefix + f);
  }
  // The tree's q numbering: order the joint infos by the q_nr KDL gave each segment.
  std::vector<JointInfo> ordered(joints.size());
  std::vector<int> new_index(joints.size(), -1);
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const auto it = out.tree.getSegment(joints[k].child_link);
    if (it == out.tree.getSegments().end()) throw std::logic_error("assemble_robot: lost joint " + joints[k].name);
    const int q = static_cast<int>(GetTreeElementQNr(it->second));
    if (q < 0 || q >= static_cast<int>(joints.size())) throw std::logic_error("assemble_robot: bad q index");
    new_index[k] = q;
  }
  for (std::size_t k = 0; k < joints.size(); ++k) {
    JointInfo j = joints[k];
    if (!masters[k].empty())
      for (std::size_t i = 0; i < joints.size(); ++i)
        if (joints[i].name == masters[k]) j.mimic_of = new_index[i];
    ordered[static_cast<std::size_t>(new_index[k])] = j;
  }
  out.joints = std::move(ordered);
  return out;
}

void attach_frame(RobotDescription& d, const std::string& name, const std::string& link, const Iso3& link_T_frame) {
  if (name.empty()) throw std::invalid_argument("attach_frame: the new frame needs a name");
  if (!link_T_frame.matrix().allFinite())
    throw std::invalid_argument("attach_frame: the pose of '" + name + "' on '" + link + "' is not finite");
  if (d.tree.getSegment(link) == d.tree.getSegments().end())
    throw std::invalid_argument("attach_frame: link '" + link + "' does not exist (frame '" + name + "')");
  if (d.tree.getSegment(name) != d.tree.getSegments().end())
    throw std::invalid_argument("attach_frame: a frame named '" + name + "' exists already");
  d.tree.addSegment(KDL::Segment(name, KDL::Joint(name + "_fixed", KDL::Joint::Fixed), to_kdl(link_T_frame)), link);
  d.fixed_joints.push_back(name + "_fixed");
}

void JugglingRobotDescription::validate() const {
  const Validator v("JugglingRobotDescription");
  v.require(!parts.empty(), "parts", parts.size(), "at least one URDF part");
  for (std::size_t k = 0; k < 2; ++k) {
    const char* field = k == 0 ? "paddles[right].frame" : "paddles[left].frame";
    v.require(!paddles[k].frame.empty(), field, "\"\"", "the name of the paddle's frame");
    v.require(paddles[k].link_T_paddle.matrix().allFinite(), k == 0 ? "paddles[right].pose" : "paddles[left].pose",
              "non-finite", "a finite pose");
  }
  v.require(paddles[0].frame != paddles[1].frame, "paddles", paddles[0].frame, "two different paddle frames");
  v.range("paddle_radius", paddle_radius, 1e-3, 1.0, "a radius in [0.001, 1] m");
  v.require(gaze_axis.allFinite() && gaze_axis.norm() > 1e-9, "gaze_axis", gaze_axis.transpose(), "a non-zero axis");
  v.require(gaze_rest_offset.allFinite(), "gaze_rest_offset", gaze_rest_offset.transpose(), "a finite offset");
  for (const auto& g : initial_guess)
    v.require(std::isfinite(g.second), "initial_guess", g.first + " = " + std::to_string(g.second), "finite values");
  v.require(std::isfinite(rest_tolerance.position) && rest_tolerance.position > 0 && rest_tolerance.position <= 1e-2,
            "rest_tolerance.position", rest_tolerance.position, "a tolerance in (0, 0.01] m");
  v.require(std::isfinite(rest_tolerance.orientation) && rest_tolerance.orientation > 0 &&
                rest_tolerance.orientation <= 1e-2,
            "rest_tolerance.orientation", rest_tolerance.orientation, "a tolerance in (0, 0.01] rad");
  clik.validate();
}

JugglingRobot::JugglingRobot(const JugglingRobotDescription& description, const std::array<PoseTarget, 2>& rest)
    : description_(description) {
  description_.validate();
  for (const auto& r : rest)
    if (!r.world_p.allFinite() || !r.world_q.coeffs().allFinite())
      throw std::invalid_argument("JugglingRobot: a rest pose is not finite");
  RobotDescription d = assemble_robot(description_.parts);
  for (const auto& m : description_.paddles)
    if (!m.link.empty()) attach_frame(d, m.frame, m.link, m.link_T_paddle);
  auto model = std::make_shared<const RobotModel>(d);
  assembled_ = std::move(d);
  for (int k = 0; k < 2; ++k) paddle_frames_[static_cast<std::size_t>(k)] = model->require_frame(description_.paddles[static_cast<std::size_t>(k)].frame);
  frames_.end_effectors = {description_.paddles[0].frame, description_.paddles[1].frame};
  if (!description_.gaze_frame.empty()) {
    model->require_frame(description_.gaze_frame);
    frames_.gaze_frame = description_.gaze_frame;
    frames_.gaze_axis = description_.gaze_axis.normalized();
  }
  clik_options_ = description_.clik;
  for (const auto& j : description_.locked_joints) {
    model->require_joint(j);
    if (std::find(clik_options_.locked_joints.begin(), clik_options_.locked_joints.end(), j) ==
        clik_options_.locked_joints.end())
      clik_options_.locked_joints.push_back(j);
  }
  model_ = model;
  q_guess_ = VecX::Zero(model_->nq());
  for (const auto& g : description_.initial_guess) q_guess_[model_->require_joint(g.first)] = g.second;
  for (int i = 0; i < model_->nq(); ++i)
    q_guess_[i] = std::clamp(q_guess_[i], model_->lower_limits()[i], model_->upper_limits()[i]);
  model_->apply_mimic(q_guess_);
  auto clik = make_clik();
  const Vec3 gaze_point = 0.5 * (rest[0].world_p + rest[1].world_p) + description_.gaze_rest_offset;
  q_rest_ = solve_rest_configuration(*clik, q_guess_, rest, gaze_point, description_.rest_tolerance);
}

std::unique_ptr<Clik> JugglingRobot::make_clik() const {
  return std::make_unique<Clik>(model_, frames_, clik_options_);
}

std::unique_ptr<Clik> JugglingRobot::make_clik(const ClikOptions& options) const {
  return std::make_unique<Clik>(model_, frames_, options);
}

VecX solve_rest_configuration(Clik& clik, const VecX& q0, const std::array<PoseTarget, 2>& targets,
                              const Vec3& gaze_point, const RestSolveTolerance& tolerance) {
  if (clik.num_end_effectors() != 2)
    throw std::invalid_argument("solve_rest_configuration: the Clik must control the two paddles");
  const RobotModel& m = clik.model();
  if (q0.size() != m.nq())
    throw std::invalid_argument("solve_rest_configuration: the initial guess has " + std::to_string(q0.size()) +
                                " joints, the model " + std::to_string(m.nq()));
  VecX q = q0;
  GazeTarget gaze;
  gaze.active = clik.gaze_frame() >= 0;
  gaze.world_p = gaze_point;
  // The solve aims at 1e-10 m and rad (the rest pose is every run's starting point); what
  // it must reach to be accepted is the tolerance (RestSolveTolerance, micrometres).
  const ClikResult r = clik.solve(q, targets.data(), gaze, 20000, 1e-10, 1e-10);
  const char* paddle_names[2] = {"right", "left"};
  bool reached = static_cast<int>(r.status) >= 0;
  std::ostringstream miss;
  for (int k = 0; k < 2; ++k) {
    const double dp = r.position_error[static_cast<std::size_t>(k)], dr = r.orientation_error[static_cast<std::size_t>(k)];
    if (dp > tolerance.position || dr > tolerance.orientation) {
      reached = false;
      miss << (miss.tellp() > 0 ? "; " : "") << "the " << paddle_names[k] << " paddle ends " << dp << " m and " << dr
           << " rad from its rest pose";
    }
  }
  if (!reached) {
    std::ostringstream os;
    os << "the paddle rest poses are out of reach: "
       << (miss.tellp() > 0 ? miss.str() : std::string("CLIK failed (") + to_string(r.status) + ")")
       << " (tolerance " << tolerance.position << " m, " << tolerance.orientation << " rad)";
    // The joints that stop it: those the solve left at a position limit.
    std::string at_limit;
    for (int i = 0; i < m.nq(); ++i) {
      const double lo = m.lower_limits()[i], hi = m.upper_limits()[i];
      const double margin = 1e-6 * std::max(1.0, std::isfinite(hi - lo) ? hi - lo : 1.0);
      if (q[i] <= lo + margin || q[i] >= hi - margin) {
        std::ostringstream j;
        j << (at_limit.empty() ? "" : ", ") << "'" << m.joints()[static_cast<std::size_t>(i)].name << "' at its "
          << (q[i] <= lo + margin ? "lower" : "upper") << " limit " << (q[i] <= lo + margin ? lo : hi);
        at_limit += j.str();
      }
    }
    if (!at_limit.empty()) os << "; joints at a position limit: " << at_limit;
    os << "; move the rest poses, the robot's base pose or the initial guess";
    throw std::runtime_error(os.str());
  }
  for (int i = 0; i < m.nq(); ++i)
    if (q[i] < m.lower_limits()[i] - 1e-9 || q[i] > m.upper_limits()[i] + 1e-9) {
      const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
      std::ostringstream os;
      os << "the rest configuration puts joint '" << j.name << "' at " << q[i] << ", outside its limits ["
         << m.lower_limits()[i] << ", " << m.upper_limits()[i] << "]";
      if (j.is_mimic())
        os << "; it mimics '" << m.joints()[static_cast<std::size_t>(j.mimic_of)].name
           << "', which moves it: lock that master joint (robot.locked_joints) or give it an initial guess "
              "that keeps this one inside";
      throw std::runtime_error(os.str());
    }
  return q;
}

}  // namespace juggler::robot
