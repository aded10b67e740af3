#pragma once
// The browser replay of a run (docs/replay.md): write_replay() puts beside a run's CSV
// files
//
//   replay.html          the page (copied from the viewer folder), opens from file://
//   juggler-viewer.js    the bundled viewer (three.js + urdf-loader, one classic script)
//   replay_data.js       the run: `window.JUGGLER_REPLAY = {...};` (format in docs/replay.md)
//   replay_links.json    per-frame world poses of every URDF link, ball and paddles
//
// ReplayData is a plain record that does not depend on the simulator's types: whoever
// runs something fills it (the simulator's recorder, a synthetic generator, a log).
//
//   sim::ReplayData d;
//   d.name = "case1"; d.urdf_xml = text; d.joint_names = names; ...   // frames, impacts
//   std::string error;
//   if (!sim::write_replay(d, "juggler_output/case1", sim::default_viewer_dir(), &error))
//     std::fprintf(stderr, "replay not written: %s\n", error.c_str());
//
// Thinning (ReplayOptions): a frame closer in time than `gap` to the last kept one is
// dropped (the first and the last are always kept), with gap = 1 / max_frame_rate, or
// duration / (max_frames - 2) when that is wider (a long run: at most max_frames
// remain). The page interpolates linearly between frames and puts the recorded ball
// centre of every impact in the ball's track, so the kink at a hit is drawn where it
// happened (docs/replay.md, "Thinning").
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <juggler/core/types.h>

namespace juggler::sim {

struct ReplayData {
  std::string name = "run";            ///< run name (page title, panel)
  std::string urdf_xml;                ///< robot description text ("" = no robot: paddles only)
  std::string urdf_dir;                ///< folder of the URDF file (resolves relative and package:// meshes)
  Eigen::Isometry3d world_T_root = Eigen::Isometry3d::Identity();  ///< URDF root link in the world frame
  std::vector<std::string> joint_names;  ///< order of q (URDF joint names); joints not listed stay at 0
  double ball_radius = 0.02;           ///< m
  double paddle_radius = 0.15;         ///< m

  // Frames (all the same length, times strictly increasing; q empty when there is no robot).
  std::vector<double> t;                           ///< s
  std::vector<Eigen::VectorXd> q;                  ///< per frame, joint_names.size() entries
  std::vector<Vec3> ball;                          ///< ball centre per frame (world, m)
  std::vector<std::array<Vec3, 2>> paddle_p;       ///< surface centre of paddle 0 (right), 1 (left)
  std::vector<std::array<Vec3, 2>> paddle_n;       ///< unit outward normal of each paddle

  struct Impact {
    int index = 0;              ///< 1-based impact number
    double t = 0.0;             ///< s, the contact instant
    int paddle = 0;             ///< 0 right, 1 left: the paddle that hit
    Vec3 point = Vec3::Zero();          ///< recorded ball centre at the contact
    Vec3 planned_point = Vec3::Zero();  ///< planned ball centre at the impact
    Vec3 target = Vec3::Zero();         ///< p_des of this impact's throw
    double error = 0.0;         ///< m, the SPEC-7 error at this impact (docs/model.md section 7)
  };
  std::vector<Impact> impacts;  ///< in time order
};

struct ReplayOptions {
  double max_frame_rate = 60.0;      ///< frames per second of run time kept, in [1, 10000]
  std::size_t max_frames = 30000;    ///< after the rate rule, in [2, 10^7] (8.3 min at 60/s)
  bool links_json = true;            ///< write replay_links.json (needs a robot)
  /// Mesh files next to the URDF are embedded (base64) up to this many bytes in all;
  /// the rest fall back to collision primitives or bounding shapes in the page.
  std::size_t max_mesh_bytes = 32u << 20;
  /// Throws std::invalid_argument "ReplayOptions.field = value: expected ...".
  void validate() const;
};

/// What write_replay wrote.
struct ReplayFiles {
  std::string html, viewer_script, data_script, links_json;
  std::size_t source_frames = 0, frames = 0;   ///< before and after thinning
  std::size_t embedded_meshes = 0;
  std::vector<std::string> missing_meshes;     ///< mesh filenames not found or not embedded
};

/// The viewer files write_replay copies: replay.html and juggler-viewer.js.
inline constexpr const char* kReplayHtml = "replay.html";
inline constexpr const char* kViewerScript = "juggler-viewer.js";

/// The frame indices kept by the thinning rule above (t strictly increasing).
std::vector<std::size_t> thin_frames(const std::vector<double>& t, const ReplayOptions& options = {});

/// Checks the data: sizes agree, every number finite, times strictly increasing, normals
/// of unit length, impacts in time order. Returns "" when fine, else what is wrong
/// ("ball[12].y is nan"). write_replay also checks the URDF loads and names the joints.
std::string check_replay(const ReplayData& d);

/// Writes the replay into out_dir (created). Returns false and says why in `error` (the
/// data are bad, viewer_dir lacks replay.html or juggler-viewer.js, the URDF does not
/// load, a file cannot be written). Never throws.
bool write_replay(const ReplayData& d, const std::string& out_dir, const std::string& viewer_dir,
                  std::string* error = nullptr, const ReplayOptions& options = {}, ReplayFiles* files = nullptr);

/// The viewer folder to use: $JUGGLER_VIEWER_DIR if set, else the build tree's viewer
/// folder, else the install prefix's share/juggler/viewer, whichever holds both files;
/// "" when none does.
std::string default_viewer_dir();

}  // namespace juggler::sim
