import json, os, tempfile
import numpy as np
import juggler

# Case 1's outputs, the replay included (docs/replay.md), in a folder of its own
s = juggler.load_scenario(juggler.data_file("scenarios/case1.yaml"))
out = juggler.run_with_outputs(s, output_dir=os.path.join(tempfile.mkdtemp(), "case1"), figures=False,
                               allow_outside_output=True)
d = json.load(open(os.path.join(out.dir, "replay_links.json")))
k = d["links"].index("right_paddle")
worst = 0.0
for f in d["frames"]:
    x, y, z, qx, qy, qz, qw = f["poses"][k]
    worst = max(worst, float(np.linalg.norm(np.array([x, y, z]) - f["paddles"][0]["p"])))
print(f"{len(d['frames'])} frames; right_paddle link off the recorded paddle centre by at most {worst:.1e} m")
print(f"within 1e-5 m: {worst < 1e-5}")
