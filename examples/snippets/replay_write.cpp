// A browser replay of data of your own (docs/replay.md): a ball thrown straight up over a
// paddle at rest, 1 s at 1 kHz, no robot. The page keeps at most 60 frames per second of
// run time ("Thinning").
#include <cstdio>
#include <string>

#include <juggler/replay/replay.h>
using namespace juggler;

int main() {
  sim::ReplayData d;                        // plain data, no simulator types
  d.name = "toss";                          // d.urdf_xml = "" : no robot (paddles only)
  for (int i = 0; i <= 1000; ++i) {         // per frame: t, ball, paddle centres and normals
    const double t = 1e-3 * i;
    d.t.push_back(t);
    d.ball.push_back(Vec3(0.0, 0.0, 0.02 + 4.9 * t - 4.905 * t * t));
    d.paddle_p.push_back({Vec3(0.0, 0.0, 0.0), Vec3(0.7, 0.0, 0.0)});
    d.paddle_n.push_back({Vec3::UnitZ(), Vec3::UnitZ()});
  }
  d.impacts.push_back({1, 0.0, 0, d.ball[0], d.ball[0], Vec3::Zero(), 0.0});  // index, t, paddle, point, planned, target, error
  std::string error;
  sim::ReplayFiles files;
  if (!sim::write_replay(d, "out/toss", sim::default_viewer_dir(), &error, {}, &files)) {
    std::fprintf(stderr, "replay not written: %s\n", error.c_str());
    return 1;
  }
  std::printf("replay: %s (%zu of %zu frames)\n", files.html.c_str(), files.frames, files.source_frames);
  return 0;
}
