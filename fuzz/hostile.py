#!/usr/bin/python3
"""The hostile-input corpus (docs/bad_input.md, "The hostile-input corpus").

Regenerates every bad or hostile input of the reliability review into a folder, each
with its expected verdict, and (with --run) feeds each to the program that reads it
untrusted: build/examples/run_scenario, build/examples/juggler_sweep or the Python
module (a fresh interpreter per input), as a subprocess with an argument vector (no
shell), a 10 s hang timeout and a 2 GiB address-space limit. A verdict is either

  error: <text>   the program refuses the input (non-zero exit, no signal) with a
                  message containing <text>;
  ok: <text>      the program accepts it (exit 0) and its output contains <text>
                  (the correct result, e.g. "status=ok", "OK 2");

plus optional texts the output must not contain (a leak) and files that must not
exist afterwards (a command that ran). Outcomes: pass, crash (killed by a signal), hang
(timeout), silent (accepted what must be refused), wrong (refused what must pass, the
wrong message, a wrong result, a leak). The run prints one line per input and

  RESULT fuzz_hostile inputs=N crashes=C hangs=H silent=S worst_s=T wrong=W

and exits 0 only when C = H = S = W = 0.

  /usr/bin/python3 fuzz/hostile.py OUT_DIR                     # generate only
  /usr/bin/python3 fuzz/hostile.py OUT_DIR --run --bin BUILD/examples --python BUILD/python
"""
import argparse
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import textwrap
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
SCENARIOS = os.path.join(SOURCE, "examples", "scenarios")
ROBOTS = os.path.join(SOURCE, "examples", "robot")
TIMEOUT_S = 10.0
MEMORY_LIMIT = 2 << 30


# ---- the inputs ----------------------------------------------------------------------

def urdf(body, name="r"):
    return '<robot name="%s">%s</robot>\n' % (name, body)


LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def one_joint(axis="0 0 1", limit=LIMIT, inertial=""):
    return urdf('<link name="a"/><link name="b">%s</link><joint name="j" type="revolute"><parent link="a"/>'
                '<child link="b"/><origin xyz="0 0 0.5"/><axis xyz="%s"/>%s</joint>' % (inertial, axis, limit))


def inertial(mass, ixx, iyy, izz):
    return ('<inertial><mass value="%s"/><inertia ixx="%s" iyy="%s" izz="%s" ixy="0" ixz="0" iyz="0"/>'
            '</inertial>' % (mass, ixx, iyy, izz))


KINEMATIC = """name: hostile
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
schedule:
  intervals: [0.3, 0.5, 0.5]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
  timing: consistent
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: kinematic
"""


class Corpus:
    """The inputs and their verdicts, written into `root`."""

    def __init__(self, root):
        self.root = root
        self.cases = []

    def path(self, name):
        return os.path.join(self.root, name)

    def write(self, name, data):
        p = self.path(name)
        with open(p, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        return p

    def fifo(self, name):
        p = self.path(name)
        if os.path.lexists(p):
            os.remove(p)
        os.mkfifo(p, 0o600)
        return p

    def add(self, name, program, args, expect, forbid=(), absent=(), what=""):
        self.cases.append({"name": name, "program": program, "args": args, "expect": expect,
                           "forbid": list(forbid), "absent": list(absent), "what": what})

    def python(self, name, body, expect, forbid=(), what=""):
        """A Python snippet: prints its result; a ValueError/RuntimeError is an error."""
        code = ("import math, sys\nimport numpy as np\nimport juggler as j\ntry:\n" + textwrap.indent(body, "    ") +
                "\nexcept (ValueError, RuntimeError) as e:\n    print('ERROR', type(e).__name__, e)\n"
                "    sys.exit(3)\n")
        self.write(name + ".py", code)
        self.add(name, "python", [self.path(name + ".py")], expect, forbid, what=what)


def generate(root):
    if os.path.isdir(root):
        shutil.rmtree(root)
    os.makedirs(root)
    c = Corpus(root)
    case1 = os.path.join(SCENARIOS, "case1.yaml")

    # -- files that are not files: refused after open + fstat, before any read --------
    fifo_urdf = c.fifo("fifo.urdf")
    fifo_yaml = c.fifo("fifo.yaml")
    folder = c.path("a_folder.yaml")
    os.makedirs(folder)
    c.add("urdf_fifo_python", "python_urdf", [fifo_urdf], "error: is a FIFO", what="a FIFO given as the URDF")
    c.add("urdf_fifo_run_scenario", "run_scenario", [case1, "--urdf", fifo_urdf, "--no-figures", "--out",
                                                     c.path("out_fifo")], "error: is a FIFO")
    c.add("urdf_dev_zero", "python_urdf", ["/dev/zero"], "error: is a character device")
    c.add("urdf_folder", "python_urdf", [folder], "error: is a folder")
    c.add("scenario_fifo", "run_scenario", [fifo_yaml, "--no-figures"], "error: is a FIFO")
    c.add("scenario_dev_zero", "run_scenario", ["/dev/zero", "--no-figures"], "error: is a character device")
    c.add("scenario_folder", "run_scenario", [folder, "--no-figures"], "error: is a folder")
    c.add("sweep_dev_zero", "juggler_sweep", ["/dev/zero", "--samples", "2", "--no-figures", "--out",
                                              c.path("out_sweep0")], "error: is a character device")
    c.add("sweep_fifo", "juggler_sweep", [fifo_yaml, "--samples", "2", "--no-figures", "--out",
                                          c.path("out_sweep1")], "error: is a FIFO")
    c.add("scenario_fifo_python", "python_scenario", [fifo_yaml], "error: is a FIFO")

    # -- sizes, checked before reading ---------------------------------------------------
    big_list = "name: big\nball: {position: [" + ",".join(["0"] * 8000000) + "]}\n"   # 16 MB
    c.add("scenario_16MB_list", "run_scenario", [c.write("list_16MB.yaml", big_list), "--no-figures"],
          "error: more than the limit of 1048576 bytes")
    del big_list
    nodes = "name: nodes\nball: {position: [" + ",".join(["0"] * 400000) + "]}\n"  # 0.8 MB, 400,000 nodes
    c.add("scenario_400k_nodes", "run_scenario", [c.write("many_yaml_items.yaml", nodes), "--no-figures"],
          "error: nodes", what="under 1 MB, over 100,000 YAML nodes")
    c.add("urdf_5MB", "python_urdf", [c.write("big.urdf", urdf("<link name=\"a\"/>" + " " * (5 << 20)))],
          "error: more than the limit of 4194304 bytes")

    # -- the attribute flood: linear pre-scan, a cap per element --------------------------
    flood = '<robot name="r"><link name="a" ' + "".join('a%d="" ' % i for i in range(300000)) + "/></robot>"
    c.add("urdf_attribute_flood", "python_urdf", [c.write("attribute_flood.urdf", flood)],
          "error: more than 64 attributes", what="3.2 MB, 300,000 attributes on one element")
    element = "<x " + "".join('b%d="" ' % i for i in range(64)) + "/>"
    wide = '<robot name="r"><link name="a"/>' + element * (((4 << 20) - 64) // len(element)) + "</robot>"
    c.add("urdf_4MiB_of_64_attributes", "python_urdf", [c.write("wide_4MiB.urdf", wide)],
          "error: more than 200000 XML elements and attributes", what="4 MiB of elements with 64 attributes each")
    under = '<robot name="r"><link name="a"/>' + element * 3000 + "</robot>"
    c.add("urdf_195k_nodes_loads", "python_urdf", [c.write("under_node_cap.urdf", under)], "ok: OK root=a joints=0",
          what="the worst under the caps: 3,000 elements of 64 attributes (195,001 nodes), loads")
    many = '<robot name="r"><link name="a"/>' + "<x/>" * (((4 << 20) - 64) // 4) + "</robot>"
    c.add("urdf_1M_empty_elements", "python_urdf", [c.write("elements_1M.urdf", many)],
          "error: more than 200000 XML elements and attributes", what="4 MiB of empty elements took 3.5 s")

    # -- the loader's invariants -----------------------------------------------------------
    c.add("urdf_tiny_axis", "python_urdf", [c.write("tiny_axis.urdf", one_joint("1e-7 0 0"))],
          "error: below KDL's 1e-6")
    heavy = urdf('<link name="a">%s</link><link name="b">%s</link><joint name="j" type="fixed"><parent link="a"/>'
                 '<child link="b"/></joint>' % (inertial("1e308", 1, 1, 1), inertial("1e308", 1, 1, 1)))
    c.add("urdf_1e308_masses", "python_urdf", [c.write("masses_1e308.urdf", heavy)],
          "error: total mass of the links is not finite")
    c.add("urdf_zero_velocity", "python_urdf", [c.write("zero_velocity.urdf", one_joint(
        limit='<limit lower="-1" upper="1" effort="1" velocity="0"/>'))], "error: a zero limit is refused")
    c.add("urdf_zero_effort", "python_urdf", [c.write("zero_effort.urdf", one_joint(
        limit='<limit lower="-1" upper="1" effort="0" velocity="1"/>'))], "error: a zero limit is refused")
    c.add("urdf_triangle_inertia", "python_urdf", [c.write("triangle.urdf", one_joint(
        inertial=inertial(1, 1, 1, 3)))], "error: violates the triangle inequality")
    c.add("urdf_limits_1e308", "python_urdf", [c.write("limits_1e308.urdf", one_joint(
        limit='<limit lower="-1e308" upper="1e308" effort="1" velocity="1"/>'))],
          "error: expected finite limits within 1e9")
    c.add("urdf_two_robots", "python_urdf", [c.write("two_robots.urdf", urdf('<link name="a"/>') +
                                                      urdf('<link name="b"/>', "s"))],
          "error: a second <robot> element")
    c.add("urdf_csv_forging_name", "python_urdf", [c.write("forged_name.urdf", urdf(
        '<link name="a"/><link name="b"/><joint name="neck,tilt&#10;9,9" type="fixed"><parent link="a"/>'
        '<child link="b"/></joint>'))], "error: the name has a control character")
    c.add("urdf_valid_chain", "python_urdf", [c.write("valid.urdf", one_joint("0 0 2"))], "ok: OK root=a joints=1",
          what="a valid one-joint robot (its axis normalised): loads")

    # -- messages that leak nothing ---------------------------------------------------------
    shadow = "root:$6$s3cr3tSALT$h4shh4shh4sh:19000:0:99999:7:::\ndaemon:*:19000:0:99999:7:::\n"
    shadow_path = c.write("shadow", shadow)
    c.add("urdf_shadow_like", "python_urdf", [shadow_path], "error: not XML",
          forbid=["root:", "s3cr3t", "h4sh", "daemon"], what="robot.urdf: /etc/shadow echoed its first bytes")
    c.add("urdf_shadow_via_scenario", "run_scenario", [case1, "--urdf", shadow_path, "--no-figures", "--out",
                                                       c.path("out_shadow")], "error: not XML",
          forbid=["root:", "s3cr3t", "h4sh"])
    c.add("urdf_long_name", "python_urdf", [c.write("long_name.urdf", urdf(
        '<link name="a"/><joint name="%s" type="fixed"><parent link="a"/><child link="zz"/></joint>' % ("n" * 100000)))],
          "error: child link 'zz' is not defined", forbid=["n" * 65])

    # -- scenarios (the schema helper's parser) -------------------------------------------
    c.add("scenario_long_unknown_key", "run_scenario", [c.write("long_key.yaml", KINEMATIC + "? " + "k" * 10000 + "\n: 1\n"),
                                                        "--no-figures"], "error: " + "k" * 64,
          forbid=["k" * 65], what="a message quotes at most 64 characters of a key")
    c.add("scenario_duplicate_keys", "run_scenario", [c.write("duplicate_keys.yaml", KINEMATIC + "name: other\n"),
                                                      "--no-figures", "--out", c.path("out_dup")],
          "error: duplicate")
    c.add("scenario_second_document", "run_scenario", [c.write("second_document.yaml", KINEMATIC + "---\nname: x\n"),
                                                       "--no-figures", "--out", c.path("out_doc")],
          "error: document")
    apex = KINEMATIC.replace("""schedule:
  intervals: [0.3, 0.5, 0.5]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
  timing: consistent
""", """pattern:
  first_interval: 0.3
  first_target: [0.0, 0.0, 0.0]
  impacts: 4
  throws:
    - {hand: left, apex: -1}
    - {hand: right, interval: 0.5}
timing: {mode: chosen}
""")
    c.add("scenario_apex_negative", "run_scenario", [c.write("apex_negative.yaml", apex), "--no-figures", "--out",
                                                     c.path("out_apex")], "error: apex")
    far = KINEMATIC.replace("right: {position: [0.0, 0.0, -0.1]", "right: {position: [1e9, 0.0, -0.1]")
    c.add("scenario_rest_1e9_kinematic", "run_scenario", [c.write("rest_far.yaml", far), "--no-figures", "--out",
                                                          c.path("out_far")], "error: rest")
    c.add("scenario_valid_kinematic", "run_scenario", [c.write("valid.yaml", KINEMATIC), "--no-figures", "--out",
                                                       c.path("out_valid")], "ok: impacts=3",
          what="the valid kinematic scenario runs its three impacts")
    c.add("sweep_samples_1e7", "juggler_sweep", [case1, "--samples", "10000000", "--kinematic", "--no-figures",
                                                 "--out", c.path("out_samples")], "error: --samples")
    c.add("sweep_threads_600", "juggler_sweep", [case1, "--samples", "2", "--threads", "600", "--kinematic",
                                                 "--no-figures", "--quiet", "--out", c.path("out_threads")],
          "error: --threads")
    c.python("python_run_sweep_4096", """spec = j.SweepSpec(scenario_path=%r, samples=2, kinematic=True)
rows = j.run_sweep(spec, 4096)
print('OK', len(rows))""" % case1, "error: threads")

    # -- outputs (the outputs helper) ------------------------------------------------------
    pwned = c.path("PWNED")
    shell = KINEMATIC.replace("name: hostile", "name: shell") + "output: \"%s/a'; touch %s; echo '\"\n" % (
        c.path("out_shell"), pwned)
    c.add("scenario_shell_output", "run_scenario", [c.write("shell_output.yaml", shell)], "ok: RESULT shell",
          absent=[pwned], what="a hostile output: with gnuplot on must run nothing")
    c.add("run_scenario_shell_out", "run_scenario", [c.write("valid2.yaml", KINEMATIC), "--out",
                                                     c.path("o") + "'; touch " + pwned + "; echo '"],
          "ok: RESULT hostile", absent=[pwned])
    elsewhere = "/tmp/juggler_hostile_elsewhere"
    shutil.rmtree(elsewhere, ignore_errors=True)
    escape = KINEMATIC + "output: ../../../../../../../../../../.." + elsewhere + "\n"  # hostile: leaves the folder
    c.add("scenario_output_escapes", "run_scenario", [c.write("output_escape.yaml", escape), "--no-figures"],
          "error: output", absent=[elsewhere])
    outside = c.write("outside.txt", "keep me\n")
    os.makedirs(c.path("out_link/hostile"))
    os.symlink(outside, c.path("out_link/hostile/hostile_ball.csv"))
    c.add("planted_symlink_output", "run_scenario", [c.write("valid3.yaml", KINEMATIC), "--no-figures", "--out",
                                                     c.path("out_link")], "ok: RESULT hostile",
          what="out/k/k_ball.csv planted as a symlink to a file outside: the run replaces the folder whole and "
               "never follows the link (the outside file is unchanged)")
    c.cases[-1]["unchanged"] = {outside: "keep me\n"}

    # -- Python objects that cannot be poisoned -----------------------------------------------
    panda = os.path.join(ROBOTS, "panda.urdf")
    setup = ("r = j.Robot.from_urdf_file(%r)\nc = j.Clik(r, ['panda_link8'])\nq = r.neutral_configuration()\n"
             "T = r.forward_kinematics(q, 'panda_link8')\nt = j.PoseTarget(T[:3, 3], T[:3, :3])\n" % panda)
    c.python("python_clik_solve_2e6_steps", setup + "print('OK', c.solve(q, [t], max_steps=2000000)[1].status)",
             "error: max_steps")
    humanoid = os.path.join(ROBOTS, "semi_humanoid.urdf")
    c.python("python_clik_solve_at_the_cap", """r = j.Robot.from_urdf_file(%r)
c = j.Clik(r, ['right_paddle', 'left_paddle'])
q = r.neutral_configuration()
far = [j.PoseTarget(r.forward_kinematics(q, f)[:3, 3] + np.array([5.0, 0, 0])) for f in ('right_paddle', 'left_paddle')]
print('OK', c.solve(q, far, max_steps=25000)[1].iterations)""" % humanoid, "ok: OK 25000",
             what="the worst accepted solve: 25,000 steps of the 21-joint robot towards targets out of reach")
    c.python("python_clik_solve_nan_tolerance", setup +
             "print('OK', c.solve(q, [t], max_steps=10, position_tol=math.nan)[1].status)", "error: position_tol")
    c.python("python_clik_step_wrong_size_then_right", setup + """bad = c.step(np.zeros(3), [t])[1].status
good = c.step(q, [t])
print('OK', bad, good[1].status, good[0].shape[0] == r.nq)""", "ok: OK ClikStatus.invalid_input ClikStatus.ok True")
    for label, R in (("2R", "2 * np.eye(3)"), ("minus_R", "-np.eye(3)"), ("zero", "np.zeros((3, 3))")):
        c.python("python_pose_target_" + label, "print('OK', j.PoseTarget([0, 0, 0], %s))" % R,
                 "error: expected a rotation matrix")
    c.python("python_jacobian_nan_point", setup + "print('OK', r.jacobian(q, 'panda_link8', [math.nan, 0, 0]))",
             "error: Robot.jacobian point")
    flight = "m = j.drag_free_model()\nx = j.BallState([0, 0, 1.0], [0, 0, 0])\n"
    c.python("python_integrate_nan_normal", flight +
             "print('OK', j.integrate(m, x, 1.0, plane=([0, 0, 0], [math.nan, 0, 1], 0.02)).status)",
             "error: integrate plane normal")
    c.python("python_integrate_zero_normal", flight +
             "print('OK', j.integrate(m, x, 1.0, plane=([0, 0, 0], [0, 0, 0], 0.02)).status)",
             "error: integrate plane normal")
    c.python("python_integrate_plane_ok", flight +
             "r = j.integrate(m, x, 1.0, plane=([0, 0, 0], [0, 0, 1], 0.0))\n"
             "print('OK', r.status, abs(r.t - math.sqrt(2 / 9.81)) < 1e-6)",
             "ok: True", what="a valid plane: the event at t = sqrt(2 h / g)")
    c.python("python_lm_1e9_iterations", """o = j.LmOptions()
o.max_iterations = 1000000000
print('OK', j.least_squares(lambda x: x - 1, [0.0], options=o).x)""", "error: max_iterations")

    with open(os.path.join(root, "verdicts.json"), "w") as f:
        json.dump(c.cases, f, indent=1)
    with open(os.path.join(root, "verdicts.tsv"), "w") as f:
        for k in c.cases:
            f.write("%s\t%s\n" % (k["name"], k["expect"]))
    return c.cases


# ---- the run -----------------------------------------------------------------------------

def limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def command(case, bin_dir):
    p, a = case["program"], case["args"]
    if p in ("run_scenario", "juggler_sweep"):
        return [os.path.join(bin_dir, p)] + a
    if p == "python":
        return [sys.executable] + a
    if p == "python_urdf":
        code = ("import sys, juggler as j\ntry:\n    r = j.Robot.from_urdf_file(sys.argv[1])\n"
                "    print('OK root=%s joints=%d' % (r.root_name, r.nq))\nexcept (ValueError, RuntimeError) as e:\n"
                "    print('ERROR', e)\n    sys.exit(3)\n")
        return [sys.executable, "-c", code] + a
    if p == "python_scenario":
        code = ("import sys, juggler as j\ntry:\n    s = j.load_scenario(sys.argv[1])\n    print('OK')\n"
                "except (ValueError, RuntimeError) as e:\n    print('ERROR', e)\n    sys.exit(3)\n")
        return [sys.executable, "-c", code] + a
    raise ValueError(p)


def judge(case, rc, out, elapsed):
    kind, _, text = case["expect"].partition(": ")
    if rc is None:
        return "hang", "no answer in %.0f s" % TIMEOUT_S
    if rc < 0:
        return "crash", "killed by signal %d" % -rc
    for f in case["forbid"]:
        if f in out:
            return "wrong", "the output quotes %r" % f[:40]
    for f in case["absent"]:
        if os.path.lexists(f):
            return "silent" if kind == "ok" else "wrong", "%s exists afterwards" % f
    for f, content in case.get("unchanged", {}).items():
        with open(f) as h:
            if h.read() != content:
                return "silent", "%s was overwritten" % f
    if kind == "error":
        if rc == 0:
            return "silent", "accepted (exit 0)"
        if text not in out:
            return "wrong", "refused without %r" % text
        return "pass", ""
    if rc != 0:
        return "wrong", "refused a valid input (exit %d)" % rc
    if text not in out:
        return "wrong", "no %r in the output" % text
    return "pass", ""


def run(cases, bin_dir, python_dir, root):
    env = dict(os.environ)
    env["PYTHONPATH"] = python_dir + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    counts = {"pass": 0, "crash": 0, "hang": 0, "silent": 0, "wrong": 0}
    worst = (0.0, "")
    # A build without the Python module has no Python entry points: those inputs are
    # skipped, and said so.
    if not any(f.startswith("_juggler") for f in os.listdir(os.path.join(python_dir, "juggler"))
               if os.path.isdir(os.path.join(python_dir, "juggler"))):
        skipped = [k for k in cases if k["program"].startswith("python")]
        cases = [k for k in cases if not k["program"].startswith("python")]
        print("no Python module in %s: %d Python inputs skipped" % (python_dir, len(skipped)))
    for case in cases:
        t0 = time.monotonic()
        proc = subprocess.Popen(command(case, bin_dir), cwd=root, env=env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, preexec_fn=limits,
                                start_new_session=True)
        try:
            out, _ = proc.communicate(timeout=TIMEOUT_S)
            rc = proc.returncode
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
            rc = None
        elapsed = time.monotonic() - t0
        out = out.decode("utf-8", "replace")
        outcome, why = judge(case, rc, out, elapsed)
        counts[outcome] += 1
        worst = max(worst, (elapsed, case["name"]))
        last = out.strip().splitlines()[-1][:150] if out.strip() else ""
        print("%-40s %-7s %6.3f s  %s%s" % (case["name"], outcome, elapsed, why + " | " if why else "", last))
    shutil.rmtree("/tmp/juggler_hostile_elsewhere", ignore_errors=True)  # where an escaping output went
    print("worst: %s (%.3f s)" % (worst[1], worst[0]))
    print("RESULT fuzz_hostile inputs=%d crashes=%d hangs=%d silent=%d worst_s=%.3f wrong=%d" % (
        len(cases), counts["crash"], counts["hang"], counts["silent"], worst[0], counts["wrong"]))
    return 0 if counts["crash"] == counts["hang"] == counts["silent"] == counts["wrong"] == 0 else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="folder to write the inputs into (emptied first)")
    ap.add_argument("--run", action="store_true", help="run every input and judge it")
    ap.add_argument("--bin", default=os.path.join(SOURCE, "build", "examples"),
                    help="folder of run_scenario and juggler_sweep")
    ap.add_argument("--python", default=os.path.join(SOURCE, "build", "python"),
                    help="folder holding the juggler package")
    a = ap.parse_args()
    root = os.path.abspath(a.out)
    cases = generate(root)
    print("fuzz/hostile.py: %d inputs in %s (verdicts.tsv)" % (len(cases), root))
    if a.run:
        sys.exit(run(cases, os.path.abspath(a.bin), os.path.abspath(a.python), root))


if __name__ == "__main__":
    main()
