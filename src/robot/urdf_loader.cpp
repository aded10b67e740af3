// URDF -> KDL::Tree (see include/juggler/robot/urdf_loader.h).
//
// Three passes. (0) Guards on the raw text, before any XML parser sees it: size, UTF-8
// text (not binary), XML, and the element nesting depth that TinyXML would recurse to.
// (1) A structural check on the XML itself (TinyXML, the parser urdfdom 3 uses and
// exports), because urdfdom reports problems only on its console and returns null or,
// for a broken <inertial>, keeps the link with a zero or partial inertia; it also
// silently defaults a missing axis to (1, 0, 0). (2) urdfdom builds the model (numbers,
// poses, limits, mimic), from which the KDL tree is made, iteratively.
#include "juggler/robot/urdf_loader.h"

#include <juggler/core/file_io.h>
#include <juggler/core/validate.h>

#include <Eigen/Eigenvalues>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace juggler::robot {

const char* to_string(JointKind kind) {
  switch (kind) {
    case JointKind::kRevolute: return "revolute";
    case JointKind::kContinuous: return "continuous";
    case JointKind::kPrismatic: return "prismatic";
  }
  return "unknown";
}

int RobotDescription::joint_index(std::string_view joint_name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == joint_name) return static_cast<int>(i);
  return -1;
}

double RobotDescription::total_mass() const {
  double m = root_has_inertia ? root_inertia.getMass() : 0.0;
  for (const auto& kv : tree.getSegments()) m += GetTreeElementSegment(kv.second).getInertia().getMass();
  return m;
}

void UrdfLoadOptions::validate() const {
  const Validator v("UrdfLoadOptions");
  v.require(max_bytes >= 1 && max_bytes <= (std::size_t{256} << 20), "max_bytes", max_bytes,
            "a size in [1, 268435456] bytes (256 MiB)");
  v.require(max_xml_depth >= 2 && max_xml_depth <= 1000, "max_xml_depth", max_xml_depth, "an integer in [2, 1000]");
  v.require(max_xml_attributes >= 1 && max_xml_attributes <= 1000, "max_xml_attributes", max_xml_attributes,
            "an integer in [1, 1000] (TinyXML's duplicate check is quadratic in it)");
  v.require(max_xml_nodes >= 1 && max_xml_nodes <= 10000000, "max_xml_nodes", max_xml_nodes, "an integer in [1, 1e7]");
  v.require(max_tree_depth >= 1 && max_tree_depth <= 1000, "max_tree_depth", max_tree_depth,
            "an integer in [1, 1000] (KDL and urdfdom recurse once per level)");
}

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error("URDF: " + what); }

// ---- pass 0: the raw text ------------------------------------------------------------

// 1-based line and column of a byte offset.
std::string where(const std::string& s, std::size_t offset) {
  offset = std::min(offset, s.size());
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (s[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

// UTF-8 text without NUL bytes or control characters other than tab, LF and CR, and
// without U+FEFF, U+FFFE or U+FFFF except a leading byte-order mark. Binary data fails
// here. (Besides the message, this is what the depth scan below relies on: TinyXML then
// steps over multi-byte characters exactly as over single bytes, and never reads past
// the end of the text.)
void check_text(const std::string& s) {
  const auto* u = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = (n >= 3 && u[0] == 0xEF && u[1] == 0xBB && u[2] == 0xBF) ? 3 : 0;
  while (i < n) {
    const unsigned char c = u[i];
    if (c < 0x80) {
      if (c == 0) fail("not a text file: a NUL byte at byte " + std::to_string(i) + " (" + where(s, i) + "); binary data?");
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F)
        fail("not a text file: a control character at " + where(s, i) + "; binary data?");
      ++i;
      continue;
    }
    int len = 0;
    unsigned cp = 0;
    if (c >= 0xC2 && c <= 0xDF) { len = 2; cp = c & 0x1Fu; }
    else if (c >= 0xE0 && c <= 0xEF) { len = 3; cp = c & 0x0Fu; }
    else if (c >= 0xF0 && c <= 0xF4) { len = 4; cp = c & 0x07u; }
    bool ok = len > 0 && i + static_cast<std::size_t>(len) <= n;
    for (int k = 1; ok && k < len; ++k) {
      ok = (u[i + k] & 0xC0u) == 0x80u;
      cp = (cp << 6) | (u[i + k] & 0x3Fu);
    }
    // Overlong forms, surrogates, beyond U+10FFFF.
    if (ok) ok = !(len == 3 && cp < 0x800) && !(len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) && !(cp >= 0xD800 && cp <= 0xDFFF);
    if (!ok) fail("not a text file: invalid UTF-8 at " + where(s, i) + "; binary data?");
    if (cp == 0xFEFF || cp == 0xFFFE || cp == 0xFFFF)
      fail("not a text file: U+" + std::string(cp == 0xFEFF ? "FEFF" : cp == 0xFFFE ? "FFFE" : "FFFF") + " at " +
           where(s, i) + " (a byte-order mark or non-character inside the text)");
    i += static_cast<std::size_t>(len);
  }
}

// TinyXML 2.6.2's character classes (it counts every byte >= 127 as a letter).
bool tx_space(unsigned char c) { return std::isspace(c) || c == '\n' || c == '\r'; }
bool tx_alpha(unsigned char c) { return c < 127 ? std::isalpha(c) != 0 : true; }
bool tx_name_char(unsigned char c) {
  return (c < 127 ? std::isalnum(c) != 0 : true) || c == '_' || c == '-' || c == '.' || c == ':';
}

// The element nesting TinyXML 2.6.2 (TiXmlDocument::Parse) reaches on a text that passed
// check_text, found without recursion: a scan that consumes the text exactly as TinyXML
// does along every path it accepts (start and end tags, quoted and unquoted attribute
// values, comments, CDATA, declarations, unknown "<!...>" / "<?...>" nodes, text, and
// TinyXML's entity rule: "&#...;" skips to the next ';' when the characters before it
// back to the last '#' (or 'x') are digits). Where TinyXML stops with an error the scan
// stops too (or carries on, which can only over-count), so the depth it reports bounds
// TinyXML's recursion. It also refuses what would make TinyXML read past the end of
// the text (an unterminated comment, CDATA section or quoted attribute value).
class XmlDepthScan {
 public:
  XmlDepthScan(const std::string& s, int max_depth, int max_attributes, int max_nodes)
      : s_(s), n_(s.size()), max_depth_(max_depth), max_attributes_(max_attributes), max_nodes_(max_nodes) {}

  void run() {
    if (n_ >= 3 && s_.compare(0, 3, "\xEF\xBB\xBF") == 0) i_ = 3;  // TinyXML skips the UTF-8 mark
    for (;;) {
      skip_space();
      if (i_ >= n_) return;
      if (s_[i_] != '<') {
        if (depth_ == 0) return;  // the document ends at text outside any element
        if (!text()) return;
        continue;
      }
      if (depth_ > 0 && starts(i_, "</")) {  // the end tag "</name>" of the open element
        const std::size_t gt = s_.find('>', i_ + 2);
        if (gt == std::string::npos) return;
        i_ = gt + 1;
        --depth_;
        continue;
      }
      if (!node()) return;
    }
  }

 private:
  char at(std::size_t k) const { return k < n_ ? s_[k] : '\0'; }
  bool starts(std::size_t k, const char* t) const {
    for (; *t; ++t, ++k)
      if (at(k) != *t) return false;
    return true;
  }
  bool starts_ci(std::size_t k, const char* t) const {
    for (; *t; ++t, ++k)
      if (std::tolower(static_cast<unsigned char>(at(k))) != *t) return false;
    return true;
  }
  void skip_space() {
    while (i_ < n_ && tx_space(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  // TinyXML allocates a node per element and per attribute, urdfdom parses the text a
  // second time: their number bounds the time of a load (docs/bad_input.md).
  void count_node(std::size_t at) {
    if (++nodes_ > max_nodes_)
      fail("more than " + std::to_string(max_nodes_) + " XML elements and attributes (at " + where(s_, at) +
           "; UrdfLoadOptions::max_xml_nodes; pr2.urdf has about 4,800)");
  }
  [[noreturn]] void unterminated(std::size_t from, const char* what) const {
    fail(std::string("XML error at ") + where(s_, from) + ": " + what);
  }

  // An entity at s_[k] == '&' as TinyXML's GetEntity reads it: the index after it, or
  // npos where TinyXML fails.
  std::size_t entity(std::size_t k) const {
    if (at(k + 1) == '#' && at(k + 2) != '\0') {
      const bool hex = at(k + 2) == 'x';
      if (hex && at(k + 3) == '\0') return std::string::npos;
      const std::size_t q = s_.find(';', k + (hex ? 3 : 2));
      if (q == std::string::npos) return std::string::npos;
      for (std::size_t j = q - 1; s_[j] != (hex ? 'x' : '#'); --j) {
        const char c = s_[j];
        const bool digit = (c >= '0' && c <= '9') || (hex && ((c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F')));
        if (!digit) return std::string::npos;
      }
      return q + 1;
    }
    for (const char* e : {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"})
      if (starts(k, e)) return k + std::char_traits<char>::length(e);
    return k + 1;
  }

  // Element text up to the next '<'. False where TinyXML fails.
  bool text() {
    while (i_ < n_ && s_[i_] != '<') {
      if (s_[i_] == '&') {
        const std::size_t k = entity(i_);
        if (k == std::string::npos) return false;
        i_ = k;
      } else {
        ++i_;
      }
    }
    return true;
  }

  // A name (element or attribute). False where TinyXML fails.
  bool name() {
    if (!(i_ < n_ && (tx_alpha(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_'))) return false;
    while (i_ < n_ && tx_name_char(static_cast<unsigned char>(s_[i_]))) ++i_;
    return i_ < n_;
  }

  // name = value, at a name. False where TinyXML fails.
  bool attribute() {
    const std::size_t start = i_;
    if (!name()) return false;
    skip_space();
    if (at(i_) != '=') return false;
    ++i_;
    skip_space();
    if (i_ >= n_) return false;
    const char quote = s_[i_];
    if (quote == '"' || quote == '\'') {
      ++i_;
      while (i_ < n_ && s_[i_] != quote) {
        if (s_[i_] == '&') {
          const std::size_t k = entity(i_);
          if (k == std::string::npos) return false;
          i_ = k;
        } else {
          ++i_;
        }
      }
      if (i_ >= n_) unterminated(start, "unterminated attribute value (no closing quote)");
      ++i_;
      return true;
    }
    while (i_ < n_ && !tx_space(static_cast<unsigned char>(s_[i_])) && s_[i_] != '/' && s_[i_] != '>') {
      if (s_[i_] == '"' || s_[i_] == '\'') return false;
      ++i_;
    }
    return true;
  }

  // The node at '<' (TinyXML's Identify and the node's Parse). False where TinyXML stops.
  bool node() {
    const std::size_t start = i_;
    if (starts_ci(i_, "<?xml")) {  // declaration: attributes version / encoding / standalone
      i_ += 5;
      while (i_ < n_) {
        if (s_[i_] == '>') {
          ++i_;
          return true;
        }
        skip_space();
        if (i_ >= n_) return false;
        if (starts_ci(i_, "version") || starts_ci(i_, "encoding") || starts_ci(i_, "standalone")) {
          if (!attribute()) return false;
        } else {
          while (i_ < n_ && s_[i_] != '>' && !tx_space(static_cast<unsigned char>(s_[i_]))) ++i_;
        }
      }
      return false;
    }
    if (starts(i_, "<!--")) {
      const std::size_t end = s_.find("-->", i_ + 4);
      if (end == std::string::npos) unterminated(start, "unterminated comment (<!-- without -->)");
      i_ = end + 3;
      return true;
    }
    if (starts(i_, "<![CDATA[")) {
      const std::size_t end = s_.find("]]>", i_ + 9);
      if (end == std::string::npos) unterminated(start, "unterminated CDATA section (<![CDATA[ without ]]>)");
      i_ = end + 3;
      return true;
    }
    const unsigned char next = static_cast<unsigned char>(at(i_ + 1));
    if (starts(i_, "<!") || !(tx_alpha(next) || next == '_')) {  // unknown: up to '>'
      const std::size_t gt = s_.find('>', i_ + 1);
      i_ = gt == std::string::npos ? n_ : gt + 1;
      return true;
    }
    // An element's start tag: one level deeper than the open element (counted for an
    // empty element too, so that the depth is that of TinyXML's tree).
    ++i_;
    if (!name()) return false;
    if (depth_ + 1 > max_depth_)
      fail("elements nested more than " + std::to_string(max_depth_) + " deep at " + where(s_, start) +
           " (UrdfLoadOptions::max_xml_depth; a URDF needs about 5)");
    count_node(start);
    int attributes = 0;
    for (;;) {
      skip_space();
      if (i_ >= n_) return false;
      if (s_[i_] == '/') {  // empty element
        if (at(i_ + 1) != '>') return false;
        i_ += 2;
        return true;
      }
      if (s_[i_] == '>') {
        ++i_;
        ++depth_;
        return true;
      }
      // TinyXML checks each attribute against all earlier ones of its element (quadratic:
      // 300,000 attributes on one element took minutes): their number is capped here.
      if (++attributes > max_attributes_)
        fail("an element at " + where(s_, start) + " has more than " + std::to_string(max_attributes_) +
             " attributes (UrdfLoadOptions::max_xml_attributes; a URDF element has at most 12)");
      count_node(i_);
      if (!attribute() || i_ >= n_) return false;
    }
  }

  const std::string& s_;
  std::size_t n_;
  int max_depth_;
  int max_attributes_;
  int max_nodes_;
  int nodes_ = 0;  // elements and attributes so far
  std::size_t i_ = 0;
  int depth_ = 0;
};

// Pass 0: everything that is refused before an XML parser runs.
void check_input(const std::string& xml, const UrdfLoadOptions& options) {
  if (xml.size() > options.max_bytes)
    fail("the description is " + std::to_string(xml.size()) + " bytes, more than UrdfLoadOptions::max_bytes = " +
         std::to_string(options.max_bytes));
  check_text(xml);
  std::size_t first = (xml.size() >= 3 && xml.compare(0, 3, "\xEF\xBB\xBF") == 0) ? 3 : 0;
  while (first < xml.size() && tx_space(static_cast<unsigned char>(xml[first]))) ++first;
  if (first == xml.size()) fail("the description is empty");
  // Not XML: nothing of the text is quoted (it may be any file: docs/bad_input.md, "Messages").
  if (xml[first] != '<') fail("not XML: the text does not start with '<' (at " + where(xml, first) + ")");
  XmlDepthScan(xml, options.max_xml_depth, options.max_xml_attributes, options.max_xml_nodes).run();
}

// ---- pass 1: the XML structure -------------------------------------------------------

// A name or value of the description in a message: escaped, at most 64 characters
// (docs/bad_input.md, "Messages").
std::string in_quotes(const std::string& s) { return "'" + quote_input(s) + "'"; }
std::string quoted(const char* text) { return quote_input(text ? text : ""); }

// A link or joint name becomes a CSV column, a frame name and part of messages: no
// control characters (a decoded "&#10;" forged a CSV row), docs/bad_input.md.
void check_name(const char* name, const char* kind) {
  for (const char* c = name; *c; ++c)
    if (static_cast<unsigned char>(*c) < 0x20 || *c == 0x7F)
      fail(std::string(kind) + " " + in_quotes(name) + ": the name has a control character (names become CSV "
           "columns and frame names)");
}

bool parse_vec3(const char* text, double out[3]) {
  if (!text) return false;
  std::istringstream in(text);
  for (int i = 0; i < 3; ++i)
    if (!(in >> out[i])) return false;
  std::string rest;
  return !(in >> rest);
}

bool parse_double(const char* text, double& out) {
  if (!text) return false;
  std::istringstream in(text);
  if (!(in >> out)) return false;
  std::string rest;
  return !(in >> rest);
}

bool is_movable(const std::string& type) {
  return type == "revolute" || type == "continuous" || type == "prismatic";
}

// <origin xyz rpy> of a joint or an inertial: three finite numbers each (checked one by
// one: a sum of finite values may overflow), lengths within kMaxUrdfLength.
void check_origin(const TiXmlElement* origin, const std::string& who) {
  if (!origin) return;
  for (const char* field : {"xyz", "rpy"}) {
    const char* text = origin->Attribute(field);
    if (!text) continue;
    double v[3];
    const std::string what = who + ": <origin " + field + "=\"" + quoted(text) + "\">";
    if (!parse_vec3(text, v) || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
      fail(what + " is not three finite numbers");
    if (field[0] == 'x' && std::max({std::abs(v[0]), std::abs(v[1]), std::abs(v[2])}) > kMaxUrdfLength)
      fail(what + " has a component beyond 1e9 m in magnitude (kMaxUrdfLength)");
  }
}

// A link's <inertial>, as urdfdom reads it (it ignores its own failure to parse one and
// keeps the link with a zero or partial inertia): <mass value> a finite number >= 0,
// <inertia> with all six finite components forming a positive semi-definite tensor.
void check_inertial(const TiXmlElement* link, const std::string& who, const UrdfLoadOptions& options) {
  const TiXmlElement* inertial = link->FirstChildElement("inertial");
  if (!inertial) return;
  if (inertial->NextSiblingElement("inertial")) fail(who + " has more than one <inertial>");
  check_origin(inertial->FirstChildElement("origin"), who + " <inertial>");
  const TiXmlElement* mass = inertial->FirstChildElement("mass");
  if (!mass || !mass->Attribute("value")) fail(who + ": <inertial> has no <mass value=\"...\"/>");
  double m = 0.0;
  if (!parse_double(mass->Attribute("value"), m) || !std::isfinite(m) || m < 0.0)
    fail(who + ": <mass value=\"" + quoted(mass->Attribute("value")) + "\"> must be a finite number >= 0 (kg)");
  const TiXmlElement* inertia = inertial->FirstChildElement("inertia");
  if (!inertia) fail(who + ": <inertial> has no <inertia ixx=... iyz=.../>");
  double c[6];
  const char* names[6] = {"ixx", "iyy", "izz", "ixy", "ixz", "iyz"};
  for (int k = 0; k < 6; ++k) {
    const char* text = inertia->Attribute(names[k]);
    if (!text) fail(who + ": <inertia> has no " + names[k] + " attribute (urdfdom needs all six)");
    if (!parse_double(text, c[k]) || !std::isfinite(c[k]))
      fail(who + ": <inertia " + names[k] + "=\"" + quoted(text) + "\"> is not a finite number (kg m^2)");
  }
  Eigen::Matrix3d I;
  I << c[0], c[3], c[4], c[3], c[1], c[5], c[4], c[5], c[2];
  const Eigen::Vector3d lambda = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I, Eigen::EigenvaluesOnly).eigenvalues();
  if (!lambda.allFinite() || lambda[0] < -1e-9 * lambda.cwiseAbs().maxCoeff()) {
    std::ostringstream msg;
    msg << who << ": <inertia> is not positive semi-definite (principal moments " << lambda[0] << ", " << lambda[1]
        << ", " << lambda[2] << " kg m^2)";
    fail(msg.str());
  }
  // The principal moments of a real body satisfy the triangle inequality I1 + I2 >= I3
  // (I1 + I2 - I3 = 2 * integral of the squared distance along the third axis), to
  // rounding in the file (1e-6 of the largest).
  if (options.strict && lambda[0] + lambda[1] < lambda[2] * (1.0 - 1e-6)) {
    std::ostringstream msg;
    msg << who << ": <inertia> violates the triangle inequality (principal moments " << lambda[0] << " + " << lambda[1]
        << " < " << lambda[2] << " kg m^2; no body has such moments; UrdfLoadOptions::strict = false, a scenario's robot.strict_urdf: false or "
           "Python strict=False accepts it)";
    fail(msg.str());
  }
}

// Pass 1: the structure of the XML, with messages that name the element.
void check_structure(const std::string& xml, const UrdfLoadOptions& options) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    std::ostringstream msg;
    msg << "XML error at line " << doc.ErrorRow() << ", column " << doc.ErrorCol() << ": " << doc.ErrorDesc();
    fail(msg.str());
  }
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (!robot) fail("no <robot> element at the top level");
  if (const TiXmlElement* second = robot->NextSiblingElement("robot"))
    fail("a second <robot> element (line " + std::to_string(second->Row()) + "): a URDF describes one robot");

  std::vector<std::string> link_order;
  std::set<std::string> links;
  for (const TiXmlElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link")) {
    const char* name = e->Attribute("name");
    if (!name || !*name) fail("a <link> (line " + std::to_string(e->Row()) + ") has no name attribute");
    check_name(name, "link");
    if (!links.insert(name).second) fail("link " + in_quotes(name) + " is defined more than once");
    link_order.push_back(name);
    check_inertial(e, "link " + in_quotes(name), options);
  }
  if (links.empty()) fail("the robot has no <link>");

  struct JointXml { std::string name, type, parent, child, mimic; };
  std::map<std::string, JointXml> joints;
  std::map<std::string, std::string> parent_of;        // child link -> parent link
  std::map<std::string, std::string> joint_into;       // child link -> joint name
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    const char* name_attr = e->Attribute("name");
    if (!name_attr || !*name_attr) fail("a <joint> (line " + std::to_string(e->Row()) + ") has no name attribute");
    check_name(name_attr, "joint");
    JointXml j;
    j.name = name_attr;
    const std::string who = "joint " + in_quotes(j.name);
    if (joints.count(j.name)) fail(who + " is defined more than once");
    const char* type = e->Attribute("type");
    if (!type) fail(who + " has no type attribute");
    j.type = type;
    if (j.type == "floating" || j.type == "planar")
      fail(who + " has type " + j.type + ": unsupported (expected revolute, continuous, prismatic or fixed)");
    if (!is_movable(j.type) && j.type != "fixed")
      fail(who + " has unknown type " + in_quotes(j.type) + " (expected revolute, continuous, prismatic or fixed)");
    const TiXmlElement* parent = e->FirstChildElement("parent");
    const TiXmlElement* child = e->FirstChildElement("child");
    if (!parent || !parent->Attribute("link")) fail(who + " has no <parent link=\"...\"/>");
    if (!child || !child->Attribute("link")) fail(who + " has no <child link=\"...\"/>");
    j.parent = parent->Attribute("link");
    j.child = child->Attribute("link");
    if (!links.count(j.parent)) fail(who + ": parent link " + in_quotes(j.parent) + " is not defined");
    if (!links.count(j.child)) fail(who + ": child link " + in_quotes(j.child) + " is not defined");
    if (j.parent == j.child) fail(who + ": link " + in_quotes(j.child) + " is its own parent (a cycle)");
    if (parent_of.count(j.child))
      fail("link " + in_quotes(j.child) + " has two parent joints, " + in_quotes(joint_into[j.child]) + " and " +
           in_quotes(j.name) + " (a kinematic loop; URDF describes trees only)");
    parent_of[j.child] = j.parent;
    joint_into[j.child] = j.name;

    check_origin(e->FirstChildElement("origin"), who);
    if (is_movable(j.type)) {
      const TiXmlElement* axis = e->FirstChildElement("axis");
      if (!axis) {
        if (options.require_axis) fail(who + " of type " + j.type + " has no <axis> (URDF would default it to 1 0 0)");
      } else {
        double a[3];
        if (!parse_vec3(axis->Attribute("xyz"), a) || !std::isfinite(a[0]) || !std::isfinite(a[1]) || !std::isfinite(a[2]))
          fail(who + ": <axis xyz=...> is missing or not three finite numbers");
        // KDL treats an axis shorter than 1e-6 as zero (its Joint then gives NaN frames).
        const double norm = std::hypot(a[0], a[1], a[2]);
        if (!(norm >= 1e-6)) {
          std::ostringstream msg;
          msg << who << ": <axis> has norm " << norm << ", below KDL's 1e-6 (KDL would treat it as the zero vector)";
          fail(msg.str());
        }
      }
      const TiXmlElement* limit = e->FirstChildElement("limit");
      if (!limit && j.type != "continuous") fail(who + " of type " + j.type + " has no <limit> (lower, upper, effort, velocity)");
      if (limit) {
        double lower = 0, upper = 0, value = 0;
        const bool has_lower = limit->Attribute("lower") != nullptr, has_upper = limit->Attribute("upper") != nullptr;
        if (has_lower && !parse_double(limit->Attribute("lower"), lower)) fail(who + ": <limit lower> is not a number");
        if (has_upper && !parse_double(limit->Attribute("upper"), upper)) fail(who + ": <limit upper> is not a number");
        if (j.type != "continuous") {
          // Finite and within kMaxUrdfLength (1e308 made the range, upper - lower, infinite).
          for (const double v : {lower, upper})
            if (!(std::abs(v) <= kMaxUrdfLength)) {
              std::ostringstream msg;
              msg << who << ": <limit> lower " << lower << ", upper " << upper
                  << ": expected finite limits within 1e9 (rad or m, kMaxUrdfLength)";
              fail(msg.str());
            }
          if (lower > upper) {
            std::ostringstream msg;
            msg << who << ": <limit> lower (" << lower << ") is greater than upper (" << upper << ")";
            fail(msg.str());
          }
        }
        for (const char* field : {"velocity", "effort"}) {
          const char* text = limit->Attribute(field);
          if (!text) continue;
          if (!parse_double(text, value) || !std::isfinite(value) || !(value >= 0.0))
            fail(who + ": <limit " + field + "=\"" + quoted(text) + "\"> must be a finite number > 0");
          // A zero limit is an error (it used to mean "unlimited"; a joint that must not
          // move is a fixed joint or ClikOptions::locked_joints): docs/bad_input.md.
          if (value == 0.0 && options.strict)
            fail(who + ": <limit " + field + "=\"0\">: a zero limit is refused (make the joint fixed, or lock it "
                 "with ClikOptions::locked_joints; UrdfLoadOptions::strict = false, a scenario's robot.strict_urdf: false "
                 "or Python strict=False reads 0 as no limit)");
        }
      }
    }
    if (const TiXmlElement* mimic = e->FirstChildElement("mimic")) {
      const char* target = mimic->Attribute("joint");
      if (!target || !*target) fail(who + ": <mimic> has no joint attribute");
      if (!is_movable(j.type)) fail(who + " of type " + j.type + " cannot mimic another joint");
      j.mimic = target;
      for (const char* field : {"multiplier", "offset"}) {
        double value = 0.0;
        const char* text = mimic->Attribute(field);
        if (text && (!parse_double(text, value) || !std::isfinite(value)))
          fail(who + ": <mimic " + field + "=\"" + quoted(text) + "\"> is not a finite number");
      }
    }
    joints[j.name] = j;
  }
  for (const auto& kv : joints) {
    const JointXml& j = kv.second;
    if (j.mimic.empty()) continue;
    const std::string who = "joint " + in_quotes(j.name);
    auto it = joints.find(j.mimic);
    if (it == joints.end()) fail(who + " mimics joint " + in_quotes(j.mimic) + ", which is not defined");
    if (j.mimic == j.name) fail(who + " mimics itself");
    if (!is_movable(it->second.type)) fail(who + " mimics the " + it->second.type + " joint " + in_quotes(j.mimic));
    if (!it->second.mimic.empty())
      fail(who + " mimics " + in_quotes(j.mimic) + ", which is itself a mimic joint (chains are not supported)");
  }

  // Roots and cycles: every link but one has exactly one parent (checked above).
  std::vector<std::string> roots;
  for (const auto& l : link_order)
    if (!parent_of.count(l)) roots.push_back(l);
  auto describe_cycle = [&](std::string start) {
    // Follow parents until a link repeats: that loop is the cycle.
    std::vector<std::string> path;
    std::set<std::string> seen;
    while (!seen.count(start)) {
      seen.insert(start);
      path.push_back(start);
      start = parent_of.at(start);
    }
    std::string msg = "links form a cycle: ";
    std::size_t first = 0;
    while (path[first] != start) ++first;
    for (std::size_t i = path.size(); i-- > first;) msg += in_quotes(parent_of.at(path[i])) + " -> ";
    msg += in_quotes(parent_of.at(path.back()));
    return msg + " (joint " + in_quotes(joint_into.at(start)) + " closes it)";
  };
  if (roots.empty()) fail(describe_cycle(link_order.front()) + "; no root link is left");
  if (roots.size() > 1) {
    std::string list;
    for (std::size_t k = 0; k < std::min<std::size_t>(roots.size(), 4); ++k) list += (k ? ", " : "") + in_quotes(roots[k]);
    if (roots.size() > 4) list += " and " + std::to_string(roots.size() - 4) + " more";
    fail("several root links (" + list + "): every link but one needs a parent joint");
  }
  // Links not reachable from the root hang from a cycle.
  std::map<std::string, std::vector<std::string>> children;
  for (const auto& kv : parent_of) children[kv.second].push_back(kv.first);
  // Depth: links on the path from the root (the root counts 1).
  std::set<std::string> reached{roots.front()};
  std::vector<std::pair<std::string, int>> stack{{roots.front(), 1}};
  int deepest = 1;
  std::string deepest_link = roots.front();
  while (!stack.empty()) {
    const auto [l, depth] = stack.back();
    stack.pop_back();
    if (depth > deepest) {
      deepest = depth;
      deepest_link = l;
    }
    for (const auto& c : children[l])
      if (reached.insert(c).second) stack.emplace_back(c, depth + 1);
  }
  for (const auto& l : link_order)
    if (!reached.count(l)) fail(describe_cycle(l));
  if (deepest > options.max_tree_depth)
    fail("the kinematic tree is " + std::to_string(deepest) + " links deep (root " + in_quotes(roots.front()) +
         " to link " + in_quotes(deepest_link) + "), more than UrdfLoadOptions::max_tree_depth = " +
         std::to_string(options.max_tree_depth) + " (KDL and urdfdom recurse once per level)");
}

KDL::Vector to_kdl(const urdf::Vector3& v) { return KDL::Vector(v.x, v.y, v.z); }
KDL::Frame to_kdl(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    to_kdl(p.position));
}

// URDF inertia: mass, centre of mass and inertia tensor about the COM in the inertial
// frame. KDL: about the link origin, in the link frame (the same conversion as
// kdl_parser's).
KDL::RigidBodyInertia to_kdl(const urdf::Inertial& i) {
  const KDL::Frame origin = to_kdl(i.origin);
  const KDL::RotationalInertia inertial_frame(i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz);
  const KDL::RigidBodyInertia rotated = origin.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), inertial_frame);
  return KDL::RigidBodyInertia(i.mass, origin.p, rotated.getRotationalInertia());
}

KDL::Joint to_kdl(const urdf::Joint& j) {
  const KDL::Frame parent_T_joint = to_kdl(j.parent_to_joint_origin_transform);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, parent_T_joint.p, parent_T_joint.M * to_kdl(j.axis), KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, parent_T_joint.p, parent_T_joint.M * to_kdl(j.axis), KDL::Joint::TransAxis);
    case urdf::Joint::FIXED:
      return KDL::Joint(j.name, KDL::Joint::None);
    default:
      fail("joint " + in_quotes(j.name) + " has an unsupported type");
  }
}

// A converted inertia must be finite (each input is, but m c c^T or a rotation of a huge
// tensor may overflow).
bool finite(const KDL::RigidBodyInertia& I) {
  const KDL::RotationalInertia R = I.getRotationalInertia();
  bool ok = std::isfinite(I.getMass());
  for (int k = 0; k < 3; ++k) ok = ok && std::isfinite(I.getCOG()(k));
  for (int k = 0; k < 9; ++k) ok = ok && std::isfinite(R.data[k]);
  return ok;
}

KDL::RigidBodyInertia inertia_of(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const KDL::RigidBodyInertia I = to_kdl(*link.inertial);
  if (!finite(I)) fail("link " + in_quotes(link.name) + ": its inertia overflows when moved to the link frame (values too large)");
  return I;
}

// The tree in depth-first order of insertion (KDL numbers the movable joints that way),
// with an explicit stack: no recursion per level.
void add_tree(const urdf::Link& root, RobotDescription& out, std::map<std::string, std::string>& mimic_names) {
  std::vector<std::pair<const urdf::Link*, std::size_t>> stack{{&root, 0}};
  while (!stack.empty()) {
    auto& [link_ptr, next] = stack.back();
    if (next == link_ptr->child_links.size()) {
      stack.pop_back();
      continue;
    }
    const urdf::Link& link = *link_ptr;
    const urdf::Link& child = *link.child_links[next++];
    const urdf::Joint& j = *child.parent_joint;
    const KDL::Frame parent_T_child = to_kdl(j.parent_to_joint_origin_transform);
    const KDL::Segment segment(child.name, to_kdl(j), parent_T_child, inertia_of(child));
    if (!out.tree.addSegment(segment, link.name)) fail("link " + in_quotes(child.name) + " could not be added to the KDL tree");
    if (j.type == urdf::Joint::FIXED) {
      out.fixed_joints.push_back(j.name);
    } else {
      JointInfo info;
      info.name = j.name;
      info.child_link = child.name;
      info.parent_link = link.name;
      info.kind = j.type == urdf::Joint::PRISMATIC ? JointKind::kPrismatic
                : j.type == urdf::Joint::CONTINUOUS ? JointKind::kContinuous
                                                    : JointKind::kRevolute;
      if (j.limits) {
        if (info.kind != JointKind::kContinuous) {
          info.lower = j.limits->lower;
          info.upper = j.limits->upper;
        }
        if (j.limits->velocity > 0.0) info.velocity = j.limits->velocity;
        if (j.limits->effort > 0.0) info.effort = j.limits->effort;
      }
      if (j.dynamics) {
        if (!std::isfinite(j.dynamics->damping) || j.dynamics->damping < 0.0 ||
            !std::isfinite(j.dynamics->friction) || j.dynamics->friction < 0.0)
          fail("joint " + in_quotes(j.name) + ": <dynamics> damping and friction must be finite and >= 0");
        info.damping = j.dynamics->damping;
        info.friction = j.dynamics->friction;
      }
      if (j.mimic) {
        info.mimic_multiplier = j.mimic->multiplier;
        info.mimic_offset = j.mimic->offset;
        mimic_names[j.name] = j.mimic->joint_name;
      }
      // KDL numbers joints in insertion order: keep joints[] aligned with q_nr.
      const unsigned q_nr = GetTreeElementQNr(out.tree.getSegment(child.name)->second);
      if (q_nr != out.joints.size()) fail("internal: KDL joint numbering out of order at joint " + in_quotes(j.name));
      out.joints.push_back(std::move(info));
    }
    stack.emplace_back(&child, 0);  // invalidates link_ptr / next: not used below
  }
}

}  // namespace

RobotDescription load_urdf_string(const std::string& xml, const UrdfLoadOptions& options) {
  options.validate();
  check_input(xml, options);
  check_structure(xml, options);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    fail("urdfdom rejected the description: " + quote_input(e.what()));
  }
  if (!model || !model->getRoot())
    fail("urdfdom rejected the description (a malformed number, pose, limit or inertial; its console message names it)");

  RobotDescription out;
  out.name = model->getName();
  out.root_link = model->getRoot()->name;
  out.tree = KDL::Tree(out.root_link);
  if (model->getRoot()->inertial) {
    out.root_inertia = inertia_of(*model->getRoot());
    out.root_has_inertia = true;
  }
  std::map<std::string, std::string> mimic_names;
  add_tree(*model->getRoot(), out, mimic_names);
  for (const auto& kv : mimic_names) {
    const int self = out.joint_index(kv.first);
    const int master = out.joint_index(kv.second);
    if (master < 0) fail("joint " + in_quotes(kv.first) + " mimics " + in_quotes(kv.second) + ", which is not a movable joint");
    out.joints[self].mimic_of = master;
  }
  const double mass = out.total_mass();
  if (!std::isfinite(mass)) fail("the total mass of the links is not finite (each is, their sum overflows)");
  return out;
}

RobotDescription load_urdf_file(const std::string& path, const UrdfLoadOptions& options) {
  options.validate();
  const std::string in_path = " [in " + path + "]";
  // A regular file of at most max_bytes, checked before reading (docs/bad_input.md).
  const std::string text = read_input_file(path, options.max_bytes, "URDF: file");
  try {
    return load_urdf_string(text, options);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + in_path);
  }
}

}  // namespace juggler::robot
