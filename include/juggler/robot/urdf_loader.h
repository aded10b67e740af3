#pragma once
// URDF -> KDL::Tree without ROS (no kdl_parser): urdfdom reads the file, this loader
// checks its structure and builds the tree. What KDL cannot hold is kept beside it:
// joint limits, mimic relations, the inertia of the root link.
//
// Conventions (the same as kdl_parser, so counts and frames match other tools):
//   - one KDL segment per URDF joint, named after the joint's child link; a URDF
//     `fixed` joint becomes a KDL joint of type None;
//   - a segment's tip frame is the joint origin (parent link -> child link at q = 0), the
//     KDL joint axis is the URDF axis expressed in the parent link frame;
//   - segment inertias are expressed in the child link frame (about its origin);
//   - KDL numbers the movable joints in depth-first order of insertion: that number
//     (TreeElement::q_nr) is the index of the joint in q and in RobotDescription::joints.
//
// Errors: every structural problem throws std::runtime_error with a message naming the
// element and the problem ("joint 'j2': parent link 'foo' is not defined", "links form a
// cycle: a -> b -> a", "joint 'j3' of type revolute has no <axis>", "joint 'j4' has type
// floating: unsupported (revolute, continuous, prismatic, fixed)"). Bad input of any kind
// (binary data, a directory, 40,000 nested elements, a 10,000-link chain, NaN or negative
// inertials) ends in such an error, never in a crash: docs/bad_input.md lists the checks.
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/tree.hpp>

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace juggler::robot {

/// Kind of a movable joint (fixed joints become KDL segments with a None joint and are
/// not listed in RobotDescription::joints).
enum class JointKind : int { kRevolute = 0, kContinuous = 1, kPrismatic = 2 };
const char* to_string(JointKind kind);

/// A movable joint as the URDF describes it, in q order (index = KDL q_nr).
struct JointInfo {
  std::string name;         ///< URDF joint name
  std::string child_link;   ///< = name of the KDL segment the joint moves
  std::string parent_link;
  JointKind kind = JointKind::kRevolute;
  /// Position limits (rad or m). Continuous joints: -inf / +inf.
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  /// |qdot| limit (rad/s or m/s); +inf when the file gives none (a 0 is refused unless
  /// UrdfLoadOptions::strict is false, which reads it as none).
  double velocity = std::numeric_limits<double>::infinity();
  double effort = std::numeric_limits<double>::infinity();   ///< N or N m; +inf if absent (0: as velocity)
  /// URDF <dynamics damping friction>: viscous damping (N m s/rad or N s/m) and Coulomb
  /// friction (N m or N), 0 when absent; a negative or non-finite value is refused.
  /// Kinematics ignores them; a physics engine's model uses them (docs/mujoco.md).
  double damping = 0.0;
  double friction = 0.0;
  /// Mimic relation q = multiplier * q[mimic_of] + offset; mimic_of = -1 if none.
  int mimic_of = -1;
  double mimic_multiplier = 1.0;
  double mimic_offset = 0.0;

  bool has_position_limits() const { return lower > -std::numeric_limits<double>::infinity() && upper < std::numeric_limits<double>::infinity(); }
  bool is_mimic() const { return mimic_of >= 0; }
};

/// What the loader returns: the KDL tree and what is kept beside it.
struct RobotDescription {
  std::string name;            ///< <robot name="...">
  KDL::Tree tree{"root"};      ///< root segment named after the URDF root link
  std::string root_link;
  /// KDL's tree root cannot carry an inertia (kdl_parser drops it with a warning): the
  /// root link's inertia is kept here, in the root link frame, and counted in
  /// total_mass(). For a fixed base it has no dynamic effect; a floating-base user
  /// adds it to the base body.
  KDL::RigidBodyInertia root_inertia = KDL::RigidBodyInertia::Zero();
  bool root_has_inertia = false;
  std::vector<JointInfo> joints;             ///< movable joints, index = q index
  std::vector<std::string> fixed_joints;     ///< names of the fixed joints

  int num_joints() const { return static_cast<int>(joints.size()); }
  /// Index of a movable joint in q, or -1 if there is none with that name.
  int joint_index(std::string_view joint_name) const;
  /// Sum of all link masses, the root link's included (kg).
  double total_mass() const;
};

/// Options of the loader.
struct UrdfLoadOptions {
  /// URDF lets a revolute/continuous/prismatic joint omit <axis> (default (1, 0, 0)).
  /// That default is a frequent modelling slip, so by default a missing axis is an error.
  bool require_axis = true;

  /// Input guards, checked before any XML parsing (docs/bad_input.md). The largest
  /// description accepted, in bytes (a URDF of the public robots is 13-50 KB; TinyXML
  /// holds ~10x the text in memory, and urdfdom parses it a second time).
  std::size_t max_bytes = std::size_t{4} << 20;   // 4 MiB
  /// The deepest element nesting accepted. TinyXML parses (and frees) nested elements
  /// by recursion, one stack frame per level, and crashes on ~40,000 levels; a URDF
  /// needs 5 (robot > link > visual > geometry > mesh), vendor extensions a few more.
  int max_xml_depth = 64;
  /// The most links on any root-to-leaf path of the kinematic tree. KDL copies a tree
  /// and urdfdom frees its links by recursion, one stack frame per level (a 10,000-link
  /// chain overflows an 8 MB stack under AddressSanitizer); 1,000 levels take well under
  /// 1 MB of stack in every build, and a real robot has a few dozen.
  int max_tree_depth = 1000;
  /// The most attributes on one element. TinyXML checks every attribute against the
  /// earlier ones of its element (quadratic: 300,000 attributes on one element took more
  /// than a minute); a URDF element has at most 12 (pr2.urdf).
  int max_xml_attributes = 64;
  /// The most XML elements and attributes in all. TinyXML allocates a node for each (twice:
  /// urdfdom parses the text again), which is what a load's time grows with: 4 MiB of
  /// empty elements (a million) took 3.5 s. pr2.urdf has about 2,300 elements and 2,500
  /// attributes (4,800 nodes), a 1,000-link chain 9,000.
  int max_xml_nodes = 200000;
  /// Physical checks that some public URDFs fail: an <inertia> whose principal moments
  /// violate the triangle inequality (I1 + I2 >= I3; pr2.urdf's sensor_mount_link and
  /// double_stereo_link, romeo.urdf's RShoulderYawLink and RElbowYawLink), and a
  /// `velocity="0"` or `effort="0"` limit (romeo.urdf's hand joints), which KDL tools
  /// read as "no limit". true: refused with the link or joint named; false: accepted
  /// (the inertia as given, a zero limit as no limit), for those files.
  bool strict = true;

  /// Throws std::invalid_argument naming the bad field (include/juggler/core/validate.h).
  void validate() const;
};

/// Largest magnitude (m) of a component of a joint or inertial <origin xyz>: with at most
/// max_tree_depth links on a path, forward kinematics then stays finite for finite q.
inline constexpr double kMaxUrdfLength = 1e9;

/// Load a URDF from an XML string. Throws std::runtime_error naming the element and the
/// problem when the description is malformed or uses an unsupported joint type, and,
/// before any XML parsing, when the text is empty, larger than options.max_bytes, not
/// UTF-8 text (binary data), not XML, nested deeper than options.max_xml_depth, with
/// an element of more than options.max_xml_attributes attributes or more than
/// options.max_xml_nodes elements and attributes in all; after it, when there
/// is a second <robot>, the tree is deeper than options.max_tree_depth, an axis is
/// shorter than KDL's 1e-6, a limit is not finite, beyond 1e9 or out of order (or 0, in
/// strict mode), an <inertial> is invalid (missing or non-finite mass or inertia,
/// negative mass, a tensor that is not positive semi-definite or, in strict mode, breaks
/// the triangle inequality), or the total mass overflows. A message quotes at most 64
/// escaped characters of the text, and none of a text that is not XML
/// (docs/bad_input.md). Throws std::invalid_argument if the options are invalid.
RobotDescription load_urdf_string(const std::string& xml, const UrdfLoadOptions& options = {});
/// Load a URDF file (read by juggler::read_input_file, core/file_io.h). Throws
/// std::runtime_error if the path is not a regular file (a directory, a FIFO, a device),
/// cannot be opened, is larger than options.max_bytes (checked before reading), or its
/// content is refused as above.
RobotDescription load_urdf_file(const std::string& path, const UrdfLoadOptions& options = {});

}  // namespace juggler::robot
