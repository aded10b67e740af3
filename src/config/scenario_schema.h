#pragma once
// The scenario's schema (private to src/sim; the reference is docs/scenario_keys.md): one
// table per options struct, rows of (key, member, range, unit, one line of doc), bound to
// the YAML sections that set them. The tables drive the parser (scenario.cpp: unknown keys,
// every generic value and its range), the sweep's effective values (sweep.cpp) and the
// generated key reference (scenario_key_reference()).
#include <functional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "juggler/config/scenario.h"

namespace juggler::sim::schema {

/// Where a scenario is parsed from: errors read "<origin>: <key>: <what>".
struct Ctx {
  std::string origin;
  std::string base_dir;
  /// Where the parse's warnings go (Scenario::warnings), or nowhere.
  std::vector<std::string>* warnings = nullptr;
  void warn(const std::string& key, const std::string& what) const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;  ///< std::runtime_error (the form)
  /// The same message as std::invalid_argument: a value outside its row's range (as the
  /// values' validation, Scenario::validate, throws; Python raises ValueError).
  [[noreturn]] void fail_value(const std::string& key, const std::string& what) const;
  /// A path relative to the scenario file's folder.
  std::string path(const std::string& p) const;
};

enum class Type { kNumber, kInteger, kBool, kText, kEnum, kVec3, kPair, kMat3, kNumbers, kSection, kList, kOther };

/// A closed or open interval of allowed numbers (every number of a row: each coordinate
/// of a vector, each end of a pair).
struct Range {
  double lo = 0.0, hi = 0.0;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const;
  std::string text() const;  ///< "(0, 1]"
};

/// One documented key: a row of a struct's table at a place of the YAML.
struct Key {
  std::string section;  ///< the mapping holding it: "planner.ball", "" (top level), "pattern.throws[]"
  std::string variant;  ///< "" or the condition of a second form of the section ("kind: camera")
  std::string key;      ///< "<joint>": any joint name
  Type type = Type::kNumber;
  Range range;          ///< numbers
  std::string unit;
  std::string doc;
  std::vector<std::pair<std::string, int>> choices;  ///< enumerations: names and values
  /// Sets the value from the YAML node (null: parsed by hand in scenario.cpp).
  std::function<void(const Ctx&, const YAML::Node&, const std::string& path, const Key& row, Scenario&)> set;
  /// The number(s) the parsed scenario uses there (null: none).
  std::function<bool(const Scenario&, std::vector<double>&)> get;
  bool active(const Scenario& s) const;  ///< the variant holds for s
  std::string path() const;              ///< section.key
};

/// Every key, in the reference's order.
const std::vector<Key>& keys();
/// The row of section (variant) and key; throws std::logic_error when there is none.
const Key& row(const std::string& section, const std::string& key, const std::string& variant = "");

// ---- reading values, each naming the key ----------------------------------------------
std::string key_text(const Ctx& c, const YAML::Node& k, const std::string& where);
/// Throws "<where>.<k>: unknown key (expected one of: ...)" for a key the section's rows
/// do not have.
void check_keys(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section,
                const std::string& variant = "");
/// Sets every key of the section that has a generic setter and is present in n.
void apply(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& section, Scenario& s,
           const std::string& variant = "");

double get_number(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row);
int get_int(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row);
bool get_bool(const Ctx& c, const YAML::Node& n, const std::string& path);
/// Text without control characters (names reach file names, CSV headers and messages).
std::string get_string(const Ctx& c, const YAML::Node& n, const std::string& path);
Vec3 get_vec3(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row);
Mat3 get_mat3(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row);
int get_choice(const Ctx& c, const YAML::Node& n, const std::string& path, const Key& row);
Eigen::Isometry3d get_pose(const Ctx& c, const YAML::Node& n, const std::string& path, const std::string& section);
Mat3 rpy_rotation(const Vec3& rpy);
/// The rotation of an rpy given at `key`, with a warning (Ctx::warn) when its angles look
/// like degrees: one beyond 2 pi, or every non-zero one a whole number with one of them >= 2.
Mat3 rpy_rotation(const Ctx& c, const Vec3& rpy, const std::string& key);

// ---- the document ---------------------------------------------------------------------
/// The limits of a scenario text (docs/bad_input.md): its size and its YAML nodes.
constexpr std::size_t kMaxBytes = 1u << 20;
constexpr long kMaxNodes = 100000;
/// The one YAML document of the text: refuses more than kMaxBytes, more than kMaxNodes
/// nodes (a pre-scan of the parser's events, before any node is built), a second
/// document, and (walking the tree) duplicate keys and more than kMaxNodes nodes with
/// aliases expanded. Throws std::runtime_error "<origin>: ...".
YAML::Node load_document(const std::string& text, const std::string& origin);
/// Walks a tree: duplicate keys and the node count (aliases expanded).
void check_tree(const Ctx& c, const YAML::Node& root);

}  // namespace juggler::sim::schema

namespace juggler::sim::detail {
/// parse_scenario of a tree (load_document's, or a copy of it the sweep changed): checks
/// the tree (check_tree), parses and validates it.
Scenario parse_scenario_tree(const YAML::Node& root, const std::string& base_dir, const std::string& origin);
}  // namespace juggler::sim::detail
