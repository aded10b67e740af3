// The replay writer (docs/replay.md): the thinning rule, its error messages, the numbers
// the page reads back, mesh embedding, and the per-frame link poses against the closed
// form of a planar two-link arm.
#include <juggler/replay/replay.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace juggler;
using sim::ReplayData;

namespace {

// Two revolute joints about z: link lengths 0.5 and 0.3 m along x, a fixed tool.
const char* kArm = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="l1"><visual><geometry><box size="0.5 0.05 0.05"/></geometry></visual></link>
  <link name="l2"><visual><geometry><mesh filename="meshes/l2.stl"/></geometry></visual></link>
  <link name="tool"><visual><geometry><mesh filename="package://arm_description/meshes/tool.dae"/></geometry></visual></link>
  <!-- <mesh filename="commented_out.stl"/> -->
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j_tool" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0.3 0 0" rpy="0 0 0"/></joint>
</robot>
)";

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// A folder with a fake viewer (the two files write_replay copies).
fs::path fake_viewer(const fs::path& root) {
  const fs::path v = root / "viewer";
  fs::create_directories(v);
  std::ofstream(v / sim::kReplayHtml) << "<html></html>\n";
  std::ofstream(v / sim::kViewerScript) << "// viewer\n";
  return v;
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("juggler_test_replay_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

ReplayData arm_data(int frames) {
  ReplayData d;
  d.name = "arm";
  d.urdf_xml = kArm;
  d.joint_names = {"j2", "j1"};  // not the URDF's order: mapped by name
  d.world_T_root = Eigen::Translation3d(1.0, -2.0, 0.5) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  for (int i = 0; i < frames; ++i) {
    d.t.push_back(0.1 * i);  // 10 frames/s: no thinning at the default 60/s
    Eigen::VectorXd q(2);
    q << -0.7 + 0.05 * i, 0.3 + 0.1 * i;  // (j2, j1)
    d.q.push_back(q);
    d.ball.push_back(Vec3(0.1 * i, 0.0, 1.0 / 3.0));
    d.paddle_p.push_back({Vec3(0, 0, 0), Vec3(0.7, 0, 0)});
    d.paddle_n.push_back({Vec3::UnitZ(), Vec3::UnitZ()});
  }
  d.impacts.push_back({1, 0.015, 0, Vec3(0.1, 1.0 / 3.0, std::nextafter(0.2, 1.0)), Vec3(0.1, 0.3, 0.2), Vec3(0.7, 0, 0), 1.0 / 7.0});
  return d;
}

/// The numbers of the `index`-th "[...]" array after `key` in text.
std::vector<double> array_after(const std::string& text, const std::string& key, std::size_t index = 0) {
  std::size_t pos = text.find(key);
  EXPECT_NE(pos, std::string::npos) << key;
  for (std::size_t k = 0; k < index && pos != std::string::npos; ++k) pos = text.find(key, pos + 1);
  std::vector<double> v;
  if (pos == std::string::npos) return v;
  const char* c = text.c_str() + text.find('[', pos) + 1;
  while (*c && *c != ']') {
    char* end = nullptr;
    v.push_back(std::strtod(c, &end));
    c = end;
    while (*c == ',' || *c == ' ') ++c;
  }
  return v;
}

/// The arrays of a "[[...],[...]]" that starts at text[pos].
std::vector<std::vector<double>> nested_at(const std::string& text, std::size_t pos) {
  std::vector<std::vector<double>> out;
  const char* c = text.c_str() + pos;
  if (*c != '[') return out;
  ++c;
  while (*c == '[') {
    ++c;
    out.emplace_back();
    while (*c && *c != ']') {
      char* end = nullptr;
      out.back().push_back(std::strtod(c, &end));
      c = end;
      if (*c == ',') ++c;
    }
    ++c;            // ']'
    if (*c == ',') ++c;
  }
  return out;
}

std::vector<unsigned char> unbase64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::vector<unsigned char> out;
  unsigned acc = 0;
  int bits = 0;
  for (const char c : s) {
    const int v = val(c);
    if (v < 0) break;  // '='
    acc = (acc << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((acc >> bits) & 0xff));
    }
  }
  return out;
}

float le_float(const unsigned char* b) {
  const std::uint32_t u = static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8) |
                          (static_cast<std::uint32_t>(b[2]) << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

}  // namespace

TEST(ReplayThinning, KeepsFramesNoCloserThanTheRateAndAlwaysTheEnds) {
  std::vector<double> t;
  for (int i = 0; i <= 2000; ++i) t.push_back(0.005 * i);  // 10 s at 200 rows/s
  sim::ReplayOptions o;
  o.max_frame_rate = 60.0;
  const auto keep = sim::thin_frames(t, o);
  ASSERT_GE(keep.size(), 2u);
  EXPECT_EQ(keep.front(), 0u);
  EXPECT_EQ(keep.back(), t.size() - 1);
  for (std::size_t i = 1; i + 1 < keep.size(); ++i) {
    const double gap = t[keep[i]] - t[keep[i - 1]];
    EXPECT_GE(gap, 1.0 / 60.0 - 1e-12);
    EXPECT_LT(gap, 1.0 / 60.0 + 0.005);  // no more than one source row further
  }
  // 1/60 s on a 5 ms grid: every 4th row (20 ms) -> 501 frames.
  EXPECT_EQ(keep.size(), 501u);
}

TEST(ReplayThinning, CapsTheFrameCountWithAnEvenStride) {
  std::vector<double> t;
  for (int i = 0; i < 100001; ++i) t.push_back(0.001 * i);
  sim::ReplayOptions o;
  o.max_frame_rate = 1e4;
  o.max_frames = 1000;
  const auto keep = sim::thin_frames(t, o);
  EXPECT_LE(keep.size(), 1000u);
  EXPECT_GE(keep.size(), 900u);
  EXPECT_EQ(keep.front(), 0u);
  EXPECT_EQ(keep.back(), t.size() - 1);
  const std::size_t stride = keep[1] - keep[0];
  for (std::size_t i = 1; i + 1 < keep.size(); ++i) EXPECT_EQ(keep[i] - keep[i - 1], stride);
}

TEST(ReplayCheck, NamesWhatIsWrong) {
  ReplayData d = arm_data(5);
  EXPECT_EQ(sim::check_replay(d), "");
  d.ball[3].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sim::check_replay(d), "ball[3].y is nan");
  d = arm_data(5);
  d.t[2] = d.t[1];
  EXPECT_NE(sim::check_replay(d).find("t[2] = 0.100000: expected times strictly increasing"), std::string::npos)
      << sim::check_replay(d);
  d = arm_data(5);
  d.paddle_n[4][1] = Vec3(0, 0, 2);
  EXPECT_NE(sim::check_replay(d).find("paddle_n[4][1] has length 2"), std::string::npos);
  d = arm_data(5);
  d.q.pop_back();
  EXPECT_NE(sim::check_replay(d).find("q has 4 frames, t has 5"), std::string::npos);
  d = arm_data(5);
  d.impacts[0].paddle = 2;
  EXPECT_NE(sim::check_replay(d).find("impacts[0].paddle = 2"), std::string::npos);
  d = arm_data(5);
  d.ball_radius = -1;
  EXPECT_NE(sim::check_replay(d).find("ball_radius"), std::string::npos);
  EXPECT_THROW(([] { sim::ReplayOptions o; o.max_frame_rate = 0; o.validate(); })(), std::invalid_argument);
}

TEST(ReplayWrite, FailsClearlyWithoutViewerFilesOrWithBadData) {
  const fs::path root = scratch("errors");
  std::string error;
  EXPECT_FALSE(sim::write_replay(arm_data(3), (root / "out").string(), (root / "nowhere").string(), &error));
  EXPECT_NE(error.find("lacks replay.html"), std::string::npos) << error;
  EXPECT_FALSE(sim::write_replay(arm_data(3), (root / "out").string(), "", &error));
  EXPECT_NE(error.find("no viewer folder"), std::string::npos) << error;
  const fs::path viewer = fake_viewer(root);
  ReplayData d = arm_data(3);
  d.joint_names[0] = "elbow";
  EXPECT_FALSE(sim::write_replay(d, (root / "out").string(), viewer.string(), &error));
  EXPECT_NE(error.find("'elbow', which is not a movable joint"), std::string::npos) << error;
  d = arm_data(3);
  d.urdf_xml = "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/></joint></robot>";
  EXPECT_FALSE(sim::write_replay(d, (root / "out").string(), viewer.string(), &error));
  EXPECT_NE(error.find("urdf_xml does not load"), std::string::npos) << error;
  sim::ReplayOptions o;
  o.max_frames = 1;
  EXPECT_FALSE(sim::write_replay(arm_data(3), (root / "out").string(), viewer.string(), &error, o));
  EXPECT_NE(error.find("ReplayOptions.max_frames = 1"), std::string::npos) << error;
  fs::remove_all(root);
}

TEST(ReplayWrite, LinkPosesAreTheClosedFormOfTheArm) {
  const fs::path root = scratch("links");
  const fs::path viewer = fake_viewer(root);
  const ReplayData d = arm_data(6);
  std::string error;
  sim::ReplayFiles files;
  ASSERT_TRUE(sim::write_replay(d, (root / "out").string(), viewer.string(), &error, {}, &files)) << error;
  EXPECT_TRUE(fs::is_regular_file(files.html));
  EXPECT_TRUE(fs::is_regular_file(files.viewer_script));
  const std::string links = read(files.links_json);
  // links in the model's frame order: base, l1, l2, tool
  EXPECT_NE(links.find("\"links\":[\"base\",\"l1\",\"l2\",\"tool\"]"), std::string::npos);
  for (int i = 0; i < 6; ++i) {
    const double q1 = d.q[static_cast<std::size_t>(i)][1], q2 = d.q[static_cast<std::size_t>(i)][0];
    const double yaw = 0.4;
    // tool in the root frame: (0.5 cos q1 + 0.3 cos(q1 + q2), 0.5 sin q1 + 0.3 sin(q1 + q2), 0.1)
    const Eigen::Vector3d local(0.5 * std::cos(q1) + 0.3 * std::cos(q1 + q2), 0.5 * std::sin(q1) + 0.3 * std::sin(q1 + q2), 0.1);
    const Eigen::Vector3d world = Eigen::Vector3d(1.0, -2.0, 0.5) + Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * local;
    // The i-th frame's poses: [[base], [l1], [l2], [tool]].
    std::size_t p = 0;
    for (int k = 0; k <= i; ++k) p = links.find("\"poses\":[", p + 1);
    ASSERT_NE(p, std::string::npos);
    const auto poses = nested_at(links, p + 8);
    ASSERT_EQ(poses.size(), 4u);
    const std::vector<double>& tool = poses[3];
    ASSERT_EQ(tool.size(), 7u);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(tool[static_cast<std::size_t>(c)], world[c], 1.5e-6) << "frame " << i;
    // orientation: a rotation about z by yaw + q1 + q2 (w >= 0)
    const double half = 0.5 * (yaw + q1 + q2);
    const double s = std::cos(half) < 0 ? -1 : 1;
    EXPECT_NEAR(tool[5], s * std::sin(half), 2e-7);
    EXPECT_NEAR(tool[6], s * std::cos(half), 2e-7);
  }
  fs::remove_all(root);
}

TEST(ReplayWrite, ImpactsReadBackExactlyAndMeshesAreEmbeddedOrListedMissing) {
  const fs::path root = scratch("data");
  const fs::path viewer = fake_viewer(root);
  const fs::path urdf_dir = root / "robot";
  fs::create_directories(urdf_dir / "meshes");
  std::ofstream(urdf_dir / "meshes" / "l2.stl", std::ios::binary) << "solid x\n";
  ReplayData d = arm_data(4);
  d.urdf_dir = urdf_dir.string();
  std::string error;
  sim::ReplayFiles files;
  ASSERT_TRUE(sim::write_replay(d, (root / "out").string(), viewer.string(), &error, {}, &files)) << error;
  const std::string js = read(files.data_script);
  ASSERT_EQ(js.rfind("// juggler replay data", 0), 0u);
  EXPECT_NE(js.find("window.JUGGLER_REPLAY = JSON.parse('{"), std::string::npos);
  // The impact numbers are the shortest round-trip form: strtod gives the same doubles.
  const std::vector<double> point = array_after(js, "\"point\":");
  ASSERT_EQ(point.size(), 3u);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(point[static_cast<std::size_t>(c)], d.impacts[0].point[c]);
  const double err = std::strtod(js.c_str() + js.find("\"error\":") + 8, nullptr);
  EXPECT_EQ(err, 1.0 / 7.0);
  // "solid x\n" in base64 (RFC 4648) is "c29saWQgeAo="; the package:// mesh is not shipped,
  // the commented-out one is not seen at all.
  EXPECT_EQ(files.embedded_meshes, 1u);
  EXPECT_NE(js.find("\"meshes/l2.stl\":{\"format\":\"stl\",\"base64\":\"c29saWQgeAo=\"}"), std::string::npos);
  ASSERT_EQ(files.missing_meshes.size(), 1u);
  EXPECT_EQ(files.missing_meshes[0], "package://arm_description/meshes/tool.dae");
  // The URDF text cannot close the script: no raw '<' in the data.
  EXPECT_EQ(js.find('<'), std::string::npos);
  // Frame data: little-endian float32 channels, base64 (decoded here by hand).
  const std::size_t at = js.find("\"ball\":{\"dtype\":\"float32\",\"per_frame\":3,\"base64\":\"");
  ASSERT_NE(at, std::string::npos);
  const std::size_t b0 = js.find("base64", at) + 9, b1 = js.find('"', b0);
  const std::vector<unsigned char> bytes = unbase64(js.substr(b0, b1 - b0));
  ASSERT_EQ(bytes.size(), 4u * 3u * 4u);  // 4 frames x 3 floats
  for (int i = 0; i < 4; ++i) {
    const float z = le_float(&bytes[static_cast<std::size_t>(12 * i + 8)]);
    const float x = le_float(&bytes[static_cast<std::size_t>(12 * i)]);
    EXPECT_EQ(z, static_cast<float>(1.0 / 3.0));
    EXPECT_EQ(x, static_cast<float>(0.1 * i));
  }
  fs::remove_all(root);
}
