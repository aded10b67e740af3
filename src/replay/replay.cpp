// The browser replay writer (docs/replay.md): replay.html and the viewer bundle copied
// from the viewer folder, the run as a classic script (replay_data.js) and the per-frame
// link poses (replay_links.json). Frame data go to the page as binary channels
// (float64 times, float32 positions, normals and joints: 0.1 um at 1 m); the impacts as
// the shortest round-trip decimal form, so the page draws them exactly; the link export
// prints fixed decimals (6 for positions: 1 um, 7 for quaternions).
#include <juggler/replay/replay.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <regex>
#include <sstream>
#include <system_error>
#include <type_traits>

#include <juggler/core/file_io.h>
#include <juggler/core/validate.h>
#include <juggler/robot/robot_model.h>
#include <juggler/robot/urdf_loader.h>
#include <juggler/viz/output_dir.h>
#include <juggler/viz/text.h>

#ifndef JUGGLER_VIEWER_BUILD_DIR
#define JUGGLER_VIEWER_BUILD_DIR ""
#endif
#ifndef JUGGLER_VIEWER_INSTALL_DIR
#define JUGGLER_VIEWER_INSTALL_DIR ""
#endif

namespace juggler::sim {

namespace fs = std::filesystem;

void ReplayOptions::validate() const {
  const Validator v("ReplayOptions");
  v.range("max_frame_rate", max_frame_rate, 1.0, 1e4, "a rate in [1, 10000] frames per second of run time");
  v.require(max_frames >= 2 && max_frames <= 10000000, "max_frames", max_frames, "an integer in [2, 10^7]");
}

std::vector<std::size_t> thin_frames(const std::vector<double>& t, const ReplayOptions& options) {
  std::vector<std::size_t> keep;
  if (t.empty()) return keep;
  keep.push_back(0);
  if (t.size() == 1) return keep;
  // The smallest gap kept: 1 / max_frame_rate, widened for a long run so that at most
  // max_frames remain ((k - 2) gaps of at least `gap` fit in the duration: k <= max_frames).
  const double duration = t.back() - t.front();
  double gap = 1.0 / options.max_frame_rate;
  if (options.max_frames > 2) gap = std::max(gap, duration / static_cast<double>(options.max_frames - 2));
  else gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i + 1 < t.size(); ++i)
    if (t[i] - t[keep.back()] >= gap * (1.0 - 1e-9)) keep.push_back(i);
  keep.push_back(t.size() - 1);
  return keep;
}

namespace {

const char* kAxis[3] = {"x", "y", "z"};

std::string where(const char* field, std::size_t i) { return std::string(field) + "[" + std::to_string(i) + "]"; }

std::string check_vec(const Vec3& v, const std::string& name) {
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(v[c])) {
      std::ostringstream os;
      os << name << "." << kAxis[c] << " is " << v[c];
      return os.str();
    }
  return "";
}

// ---- text output ----------------------------------------------------------------------
struct Out {
  std::string s;
  void raw(const char* c) { s += c; }
  void raw(const std::string& c) { s += c; }
  void ch(char c) { s.push_back(c); }
  /// Fixed-point with `decimals` digits (frame data).
  void fixed(double x, int decimals) { viz::append_fixed(s, x, decimals); }
  /// Shortest form that reads back to the same double.
  void exact(double x) { viz::append_number(s, x); }
  void integer(long long x) { s += std::to_string(x); }
  void vec_exact(const Vec3& v) {
    ch('[');
    for (int c = 0; c < 3; ++c) {
      if (c) ch(',');
      exact(v[c]);
    }
    ch(']');
  }
  /// A JSON string (also safe inside a <script>: '<' and '>' are escaped, so "</script>"
  /// in a URDF comment cannot end the script).
  void str(const std::string& x) {
    ch('"');
    for (const unsigned char c : x) {
      switch (c) {
        case '"': raw("\\\""); break;
        case '\\': raw("\\\\"); break;
        case '\n': raw("\\n"); break;
        case '\r': raw("\\r"); break;
        case '\t': raw("\\t"); break;
        case '<': raw("\\u003c"); break;
        case '>': raw("\\u003e"); break;
        default:
          if (c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            raw(buf);
          } else {
            ch(static_cast<char>(c));
          }
      }
    }
    ch('"');
  }
};

// Hand-written: 20 lines, where a Debian library would be a new dependency for one call.
std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? t[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

/// Appends the IEEE-754 bytes of x, least significant first (a JavaScript typed array on
/// any little-endian machine reads them as they are).
template <typename F>
void put_le(std::string& bytes, F x) {
  using U = std::conditional_t<sizeof(F) == 8, std::uint64_t, std::uint32_t>;
  U u;
  std::memcpy(&u, &x, sizeof u);
  for (std::size_t k = 0; k < sizeof u; ++k) bytes.push_back(static_cast<char>((u >> (8 * k)) & 0xff));
}

/// The largest viewer file read (the bundled page script is about 0.7 MB).
constexpr std::size_t kMaxViewerFileBytes = std::size_t{64} << 20;

/// A viewer file or a mesh, through the one bounded reader (regular files only, the size
/// checked before reading: docs/bad_input.md); false when it cannot be read.
bool read_file(const fs::path& p, std::string& out, std::size_t max_bytes) {
  try {
    out = read_input_file(p.string(), max_bytes, "replay input");
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

/// Through the output layer: a temporary name, renamed into place (no symlink followed,
/// no truncated file under the final name; docs/bad_input.md, "Outputs").
bool write_file(const fs::path& p, const std::string& text, std::string* error) {
  return viz::write_file_atomic(p.string(), text, error);
}

// ---- meshes -----------------------------------------------------------------------------
/// Mesh filenames as written in the URDF's <mesh filename="..."/> elements (comments
/// skipped). A plain scan, not an XML parser: the page parses the URDF itself, this only
/// picks the files to embed, so a miss costs a fallback shape, never a wrong pose.
std::vector<std::string> mesh_filenames(const std::string& xml) {
  static const std::regex comment("<!--[\\s\\S]*?-->");
  static const std::regex mesh("<mesh\\b[^>]*?\\bfilename\\s*=\\s*(\"([^\"]*)\"|'([^']*)')");
  const std::string text = std::regex_replace(xml, comment, "");
  std::vector<std::string> names;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), mesh); it != std::sregex_iterator(); ++it) {
    const std::string n = (*it)[2].matched ? (*it)[2].str() : (*it)[3].str();
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  return names;
}

/// Where a mesh named in the URDF may be on disk: relative to the URDF's folder;
/// package://pkg/rel as urdf_dir/rel, urdf_dir/../rel (the ROS layout pkg/urdf/ beside
/// pkg/meshes/) and urdf_dir/pkg/rel; file:///abs as /abs.
std::vector<fs::path> mesh_candidates(const std::string& name, const std::string& urdf_dir) {
  const fs::path dir = urdf_dir.empty() ? fs::path(".") : fs::path(urdf_dir);
  std::vector<fs::path> c;
  const std::string pkg = "package://", file = "file://";
  if (name.rfind(pkg, 0) == 0) {
    const std::string rest = name.substr(pkg.size());
    const auto slash = rest.find('/');
    if (slash == std::string::npos) return c;
    const std::string package = rest.substr(0, slash), rel = rest.substr(slash + 1);
    c.push_back(dir / rel);
    c.push_back(dir.parent_path() / rel);
    c.push_back(dir / package / rel);
  } else if (name.rfind(file, 0) == 0) {
    c.push_back(fs::path(name.substr(file.size())));
  } else {
    const fs::path p(name);
    c.push_back(p.is_absolute() ? p : dir / p);
  }
  return c;
}

std::string mesh_format(const std::string& name) {
  std::string ext = fs::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".stl") return "stl";
  if (ext == ".dae") return "dae";
  if (ext == ".obj") return "obj";
  return "";
}

void write_pose(Out& o, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond qt(T.linear());
  const Eigen::Vector3d p = T.translation();
  o.ch('[');
  for (int c = 0; c < 3; ++c) {
    o.fixed(p[c], 6);
    o.ch(',');
  }
  const double w = qt.w() < 0 ? -1.0 : 1.0;  // w >= 0: one quaternion per rotation
  o.fixed(w * qt.x(), 7);
  o.ch(',');
  o.fixed(w * qt.y(), 7);
  o.ch(',');
  o.fixed(w * qt.z(), 7);
  o.ch(',');
  o.fixed(w * qt.w(), 7);
  o.ch(']');
}

/// The JSON document as a classic script: `window.JUGGLER_REPLAY = JSON.parse('...');`.
/// A page from file:// can load a script but not fetch a file. V8 reads a string handed
/// to JSON.parse faster than the same data as an object literal (a 21 MB replay of
/// decimal numbers in Chromium 156 on the loaded 2-core machine: 5.1 s against 8.6 s to
/// the script's first statement; docs/replay.md).
std::string data_script(const std::string& json) {
  std::string s;
  s.reserve(json.size() + json.size() / 64 + 256);
  s += "// juggler replay data (docs/replay.md): loaded by replay.html as a classic script.\n";
  s += "window.JUGGLER_REPLAY = JSON.parse('";
  for (const char c : json) {
    if (c == '\\') s += "\\\\";
    else if (c == '\'') s += "\\'";
    else if (c == '\n') s += "\\n";
    else if (c == '\r') s += "\\r";
    else s += c;
  }
  s += "');\n";
  return s;
}

}  // namespace

std::string check_replay(const ReplayData& d) {
  const std::size_t n = d.t.size();
  if (n == 0) return "no frames: t is empty";
  if (d.ball.size() != n) return "ball has " + std::to_string(d.ball.size()) + " frames, t has " + std::to_string(n);
  if (d.paddle_p.size() != n) return "paddle_p has " + std::to_string(d.paddle_p.size()) + " frames, t has " + std::to_string(n);
  if (d.paddle_n.size() != n) return "paddle_n has " + std::to_string(d.paddle_n.size()) + " frames, t has " + std::to_string(n);
  const bool robot = !d.urdf_xml.empty();
  if (robot && d.q.size() != n) return "q has " + std::to_string(d.q.size()) + " frames, t has " + std::to_string(n) + " (a robot needs q per frame)";
  if (!robot && !d.q.empty()) return "q is given but urdf_xml is empty";
  if (!(std::isfinite(d.ball_radius) && d.ball_radius > 0 && d.ball_radius < 1))
    return "ball_radius = " + std::to_string(d.ball_radius) + ": expected a value in (0, 1) m";
  if (!(std::isfinite(d.paddle_radius) && d.paddle_radius > 0 && d.paddle_radius <= 1))
    return "paddle_radius = " + std::to_string(d.paddle_radius) + ": expected a value in (0, 1] m";
  if (!d.world_T_root.matrix().allFinite()) return "world_T_root is not finite";
  const Eigen::Matrix3d R = d.world_T_root.linear();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) || R.determinant() < 0)
    return "world_T_root is not a rigid transform (its rotation is not orthonormal)";
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(d.t[i])) return where("t", i) + " is " + std::to_string(d.t[i]);
    if (i > 0 && !(d.t[i] > d.t[i - 1]))
      return where("t", i) + " = " + std::to_string(d.t[i]) + ": expected times strictly increasing (t[" +
             std::to_string(i - 1) + "] = " + std::to_string(d.t[i - 1]) + ")";
    if (auto e = check_vec(d.ball[i], where("ball", i)); !e.empty()) return e;
    for (int k = 0; k < 2; ++k) {
      const std::string pk = where("paddle_p", i) + "[" + std::to_string(k) + "]";
      const std::string nk = where("paddle_n", i) + "[" + std::to_string(k) + "]";
      if (auto e = check_vec(d.paddle_p[i][static_cast<std::size_t>(k)], pk); !e.empty()) return e;
      const Vec3& nv = d.paddle_n[i][static_cast<std::size_t>(k)];
      if (auto e = check_vec(nv, nk); !e.empty()) return e;
      if (std::abs(nv.norm() - 1.0) > 1e-6) return nk + " has length " + std::to_string(nv.norm()) + ": expected a unit normal";
    }
    if (robot) {
      if (d.q[i].size() != static_cast<Eigen::Index>(d.joint_names.size()))
        return where("q", i) + " has " + std::to_string(d.q[i].size()) + " entries, joint_names has " +
               std::to_string(d.joint_names.size());
      for (Eigen::Index j = 0; j < d.q[i].size(); ++j)
        if (!std::isfinite(d.q[i][j]))
          return where("q", i) + "[" + std::to_string(j) + "] (" + d.joint_names[static_cast<std::size_t>(j)] + ") is " +
                 std::to_string(d.q[i][j]);
    }
  }
  for (std::size_t i = 0; i < d.impacts.size(); ++i) {
    const auto& m = d.impacts[i];
    const std::string w = where("impacts", i);
    if (!std::isfinite(m.t)) return w + ".t is " + std::to_string(m.t);
    if (i > 0 && m.t < d.impacts[i - 1].t) return w + ".t = " + std::to_string(m.t) + ": expected impacts in time order";
    if (m.paddle != 0 && m.paddle != 1) return w + ".paddle = " + std::to_string(m.paddle) + ": expected 0 (right) or 1 (left)";
    if (!std::isfinite(m.error) || m.error < 0) return w + ".error = " + std::to_string(m.error) + ": expected a finite value >= 0";
    if (auto e = check_vec(m.point, w + ".point"); !e.empty()) return e;
    if (auto e = check_vec(m.planned_point, w + ".planned_point"); !e.empty()) return e;
    if (auto e = check_vec(m.target, w + ".target"); !e.empty()) return e;
  }
  return "";
}

namespace {

// ---- the steps of write_replay ---------------------------------------------------------

/// The options, the data and the viewer folder: "" when fine, else what is wrong.
std::string check_inputs(const ReplayData& d, const std::string& viewer_dir, const ReplayOptions& options) {
  options.validate();
  if (const std::string e = check_replay(d); !e.empty()) return "replay data: " + e;
  if (viewer_dir.empty())
    return "no viewer folder: build the viewer (cmake target juggler_viewer, needs node and npm) or set JUGGLER_VIEWER_DIR";
  for (const char* f : {kReplayHtml, kViewerScript})
    if (!fs::is_regular_file(fs::path(viewer_dir) / f))
      return "viewer folder " + viewer_dir + " lacks " + f +
             " (build the cmake target juggler_viewer, or point JUGGLER_VIEWER_DIR at an installed share/juggler/viewer)";
  return "";
}

/// The robot model of the link export and the q index of each recorded joint: "" when
/// fine (or without a robot), else what is wrong.
std::string load_robot(const ReplayData& d, std::unique_ptr<robot::RobotModel>& model, std::vector<int>& q_of) {
  if (d.urdf_xml.empty()) return "";
  try {
    // The replay only draws the robot: the quirks strict loading refuses (placeholder
    // inertias, zero limits) change no link pose, so they are accepted here.
    robot::UrdfLoadOptions lenient;
    lenient.strict = false;
    model = std::make_unique<robot::RobotModel>(robot::load_urdf_string(d.urdf_xml, lenient));
  } catch (const std::exception& e) {
    return std::string("replay data: urdf_xml does not load: ") + e.what();
  }
  for (const auto& n : d.joint_names) {
    const int k = model->joint_index(n);
    if (k < 0) return "replay data: joint_names has '" + n + "', which is not a movable joint of the URDF";
    q_of.push_back(k);
  }
  return "";
}

/// replay.html and the viewer bundle, copied into `out`.
bool copy_viewer(const fs::path& vdir, const fs::path& out, ReplayFiles& rf, std::string* error) {
  for (const char* f : {kReplayHtml, kViewerScript}) {
    std::string content;
    if (!read_file(vdir / f, content, kMaxViewerFileBytes)) {
      if (error) *error = "cannot read " + (vdir / f).string();
      return false;
    }
    if (!write_file(out / f, content, error)) return false;
  }
  rf.html = (out / kReplayHtml).string();
  rf.viewer_script = (out / kViewerScript).string();
  return true;
}

/// The document's head: format, name, radii, the thinning.
void write_head(Out& o, const ReplayData& d, const ReplayOptions& options, const ReplayFiles& rf) {
  o.raw("{\"format\":\"juggler-replay\",\"version\":1,\"name\":");
  o.str(d.name);
  o.raw(",\"ball_radius\":");
  o.exact(d.ball_radius);
  o.raw(",\"paddle_radius\":");
  o.exact(d.paddle_radius);
  o.raw(",\"paddle_names\":[\"right\",\"left\"]");
  o.raw(",\n\"thinning\":{\"max_frame_rate\":");
  o.exact(options.max_frame_rate);
  o.raw(",\"max_frames\":");
  o.integer(static_cast<long long>(options.max_frames));
  o.raw(",\"source_frames\":");
  o.integer(static_cast<long long>(rf.source_frames));
  o.raw(",\"frames\":");
  o.integer(static_cast<long long>(rf.frames));
  o.raw("}");
}

/// The meshes the URDF names, embedded (base64) up to options.max_mesh_bytes in all; the
/// others are listed in rf.missing_meshes.
void write_meshes(Out& o, const ReplayData& d, const ReplayOptions& options, ReplayFiles& rf) {
  o.raw("\"meshes\":{");
  std::size_t bytes = 0;
  bool first = true;
  for (const std::string& name : mesh_filenames(d.urdf_xml)) {
    const std::string format = mesh_format(name);
    std::string content;
    bool found = false;
    if (!format.empty())
      for (const fs::path& p : mesh_candidates(name, d.urdf_dir)) {
        std::error_code ec;
        if (fs::is_regular_file(p, ec) && read_file(p, content, options.max_mesh_bytes)) {
          found = true;
          break;
        }
      }
    if (!found || bytes + content.size() > options.max_mesh_bytes) {
      rf.missing_meshes.push_back(name);
      continue;
    }
    bytes += content.size();
    if (!first) o.ch(',');
    first = false;
    o.raw("\n");
    o.str(name);
    o.raw(":{\"format\":\"");
    o.raw(format);
    o.raw("\",\"base64\":\"");
    o.raw(base64(content));
    o.raw("\"}");
    ++rf.embedded_meshes;
  }
  o.raw("},\"missing_meshes\":[");
  for (std::size_t i = 0; i < rf.missing_meshes.size(); ++i) {
    if (i) o.ch(',');
    o.str(rf.missing_meshes[i]);
  }
  o.raw("]");
}

/// The robot: its URDF text, folder, placement, joint names and meshes (null without one).
void write_robot(Out& o, const ReplayData& d, const ReplayOptions& options, ReplayFiles& rf) {
  o.raw(",\n\"robot\":");
  if (d.urdf_xml.empty()) {
    o.raw("null");
    return;
  }
  o.raw("{\"urdf\":");
  o.str(d.urdf_xml);
  o.raw(",\"urdf_dir\":");
  o.str(d.urdf_dir);
  o.raw(",\"world_T_root\":");
  write_pose(o, d.world_T_root);
  o.raw(",\"joint_names\":[");
  for (std::size_t j = 0; j < d.joint_names.size(); ++j) {
    if (j) o.ch(',');
    o.str(d.joint_names[j]);
  }
  o.raw("],");
  write_meshes(o, d, options, rf);
  o.raw("}");
}

/// The kept frames: one little-endian binary channel each, base64 in the JSON (a 20-minute
/// run loads in a fraction of the time its numbers as JSON text take to parse).
void write_frames(Out& o, const ReplayData& d, const std::vector<std::size_t>& keep) {
  auto channel = [&](const char* name, bool f64, int per_frame, auto&& value) {
    std::string bytes;
    bytes.reserve(keep.size() * static_cast<std::size_t>(per_frame) * (f64 ? 8 : 4));
    for (std::size_t i : keep)
      for (int c = 0; c < per_frame; ++c) {
        if (f64) put_le(bytes, value(i, c));
        else put_le(bytes, static_cast<float>(value(i, c)));
      }
    o.raw(",\n\"");
    o.raw(name);
    o.raw(f64 ? "\":{\"dtype\":\"float64\"" : "\":{\"dtype\":\"float32\"");
    o.raw(",\"per_frame\":");
    o.integer(per_frame);
    o.raw(",\"base64\":\"");
    o.raw(base64(bytes));
    o.raw("\"}");
  };
  using std::size_t;
  o.raw(",\n\"frames\":{\"count\":");
  o.integer(static_cast<long long>(keep.size()));
  channel("t", true, 1, [&](size_t i, int) { return d.t[i]; });
  channel("ball", false, 3, [&](size_t i, int c) { return d.ball[i][c]; });
  channel("paddle_p", false, 6, [&](size_t i, int c) { return d.paddle_p[i][static_cast<size_t>(c / 3)][c % 3]; });
  channel("paddle_n", false, 6, [&](size_t i, int c) { return d.paddle_n[i][static_cast<size_t>(c / 3)][c % 3]; });
  const int nqi = d.urdf_xml.empty() ? 0 : static_cast<int>(d.joint_names.size());
  channel("q", false, nqi, [&](size_t i, int c) { return d.q[i][c]; });
  o.raw("}");
}

/// The impacts, exact (shortest round-trip decimals), and the document's end.
void write_impacts(Out& o, const ReplayData& d) {
  o.raw(",\n\"impacts\":[");
  for (std::size_t i = 0; i < d.impacts.size(); ++i) {
    const auto& m = d.impacts[i];
    if (i) o.raw(",\n");
    o.raw("{\"index\":");
    o.integer(m.index);
    o.raw(",\"t\":");
    o.exact(m.t);
    o.raw(",\"paddle\":");
    o.integer(m.paddle);
    o.raw(",\"point\":");
    o.vec_exact(m.point);
    o.raw(",\"planned_point\":");
    o.vec_exact(m.planned_point);
    o.raw(",\"target\":");
    o.vec_exact(m.target);
    o.raw(",\"error\":");
    o.exact(m.error);
    o.raw("}");
  }
  o.raw("]}");
}

/// One frame of replay_links.json: time, ball, paddles and every link's world pose.
void write_link_frame(Out& l, const ReplayData& d, const robot::RobotModel& model, const robot::KinematicsData& kin,
                      std::size_t i) {
  l.raw("{\"t\":");
  l.fixed(d.t[i], 6);
  l.raw(",\"ball\":[");
  for (int c = 0; c < 3; ++c) {
    if (c) l.ch(',');
    l.fixed(d.ball[i][c], 6);
  }
  l.raw("],\"paddles\":[");
  for (int k = 0; k < 2; ++k) {
    if (k) l.ch(',');
    l.raw("{\"p\":[");
    for (int c = 0; c < 3; ++c) {
      if (c) l.ch(',');
      l.fixed(d.paddle_p[i][static_cast<std::size_t>(k)][c], 6);
    }
    l.raw("],\"n\":[");
    for (int c = 0; c < 3; ++c) {
      if (c) l.ch(',');
      l.fixed(d.paddle_n[i][static_cast<std::size_t>(k)][c], 6);
    }
    l.raw("]}");
  }
  l.raw("],\"poses\":[");
  for (int f = 0; f < model.num_frames(); ++f) {
    if (f) l.ch(',');
    write_pose(l, d.world_T_root * kin.world_T_frame[static_cast<std::size_t>(f)]);
  }
  l.raw("]}");
}

/// replay_links.json: the forward kinematics of the URDF at each kept frame.
std::string links_document(const ReplayData& d, const robot::RobotModel& model, const std::vector<int>& q_of,
                           const std::vector<std::size_t>& keep) {
  robot::KinematicsData kin(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  Out l;
  l.s.reserve(keep.size() * (static_cast<std::size_t>(model.num_frames()) * 80 + 200) + 1024);
  l.raw("{\"format\":\"juggler-replay-links\",\"version\":1,\"name\":");
  l.str(d.name);
  l.raw(",\"frame\":\"world\",\"units\":{\"length\":\"m\",\"time\":\"s\"},\"pose\":\"[x, y, z, qx, qy, qz, qw]\",");
  l.raw("\"paddle_names\":[\"right\",\"left\"],\"ball_radius\":");
  l.exact(d.ball_radius);
  l.raw(",\"paddle_radius\":");
  l.exact(d.paddle_radius);
  l.raw(",\n\"links\":[");
  for (int f = 0; f < model.num_frames(); ++f) {
    if (f) l.ch(',');
    l.str(model.frame(f).name);
  }
  l.raw("],\n\"frames\":[");
  bool first = true;
  for (std::size_t i : keep) {
    q.setZero();
    for (std::size_t j = 0; j < d.joint_names.size(); ++j) q[q_of[j]] = d.q[i][static_cast<Eigen::Index>(j)];
    robot::forward_kinematics(model, kin, q);
    if (!first) l.raw(",\n");
    first = false;
    write_link_frame(l, d, model, kin, i);
  }
  l.raw("]}\n");
  return std::move(l.s);
}

}  // namespace

bool write_replay(const ReplayData& d, const std::string& out_dir, const std::string& viewer_dir, std::string* error,
                  const ReplayOptions& options, ReplayFiles* files) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  try {
    if (std::string e = check_inputs(d, viewer_dir, options); !e.empty()) return fail(e);
    std::unique_ptr<robot::RobotModel> model;
    std::vector<int> q_of;  // joint_names[j] -> model q index
    if (std::string e = load_robot(d, model, q_of); !e.empty()) return fail(e);

    const std::vector<std::size_t> keep = thin_frames(d.t, options);
    fs::create_directories(out_dir);
    const fs::path out(out_dir);
    ReplayFiles rf;
    rf.source_frames = d.t.size();
    rf.frames = keep.size();
    if (!copy_viewer(fs::path(viewer_dir), out, rf, error)) return false;

    Out o;
    o.s.reserve(keep.size() * (d.joint_names.size() * 6 + 80) + d.urdf_xml.size() + 4096);
    write_head(o, d, options, rf);
    write_robot(o, d, options, rf);
    write_frames(o, d, keep);
    write_impacts(o, d);
    rf.data_script = (out / "replay_data.js").string();
    if (!write_file(rf.data_script, data_script(o.s), error)) return false;

    if (model && options.links_json) {
      rf.links_json = (out / "replay_links.json").string();
      if (!write_file(rf.links_json, links_document(d, *model, q_of, keep), error)) return false;
    }
    if (files) *files = std::move(rf);
    return true;
  } catch (const std::exception& e) {
    return fail(std::string("write_replay: ") + e.what());
  }
}

std::string default_viewer_dir() {
  auto has_viewer = [](const std::string& dir) {
    std::error_code ec;
    return !dir.empty() && fs::is_regular_file(fs::path(dir) / kReplayHtml, ec) &&
           fs::is_regular_file(fs::path(dir) / kViewerScript, ec);
  };
  if (const char* env = std::getenv("JUGGLER_VIEWER_DIR"); env && *env) return env;
  for (const char* dir : {JUGGLER_VIEWER_BUILD_DIR, JUGGLER_VIEWER_INSTALL_DIR})
    if (has_viewer(dir)) return dir;
  return "";
}

}  // namespace juggler::sim
