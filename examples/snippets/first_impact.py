import numpy as np
import juggler

# The first impact of case 1 (docs/model.md section 7)
solver = juggler.make_default_impact_solver()
plan = solver.solve(juggler.BallState([0.25, 0, 0.4], [1.65, -0.2, 0.05]), 0.3, 0.5, np.zeros(3))
print(plan.status, "v_plus = ({:.6f}, {:.6f}, {:.6f})".format(*plan.v_plus))

# A scenario, run and read as arrays
s = juggler.load_scenario(juggler.data_file("scenarios/case1.yaml"))
s.mode = juggler.PaddleMode.kinematic
s.output_dir = ""                                      # no files
r = juggler.run(s)
print(r.status, np.round(r.errors * 1e3, 6))           # error per impact, mm
print(juggler.result_line(s.name, r))
