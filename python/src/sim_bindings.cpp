// The scenarios in the juggler Python module (docs/python.md): load a scenario from YAML
// (file or text), adjust the few fields run_scenario's flags change, run it with the GIL
// released and read the results as NumPy arrays. Setup errors are Python exceptions with
// the C++ messages: std::invalid_argument -> ValueError, std::runtime_error -> RuntimeError
// (pybind11's standard translation).
#include "bindings.h"

#include <atomic>
#include <string>
#include <vector>

#include <juggler/config/scenario.h>
#include <juggler/replay/outputs.h>

namespace juggler::python {
namespace {

using sim::ImpactOutcome;
using sim::Scenario;
using sim::SimResult;
using sim::SimStatus;

/// One double per impact, as a NumPy array of shape (n,).
template <typename F>
py::array_t<double> per_impact(const SimResult& r, F f) {
  py::array_t<double> a(static_cast<py::ssize_t>(r.impacts.size()));
  auto v = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < r.impacts.size(); ++i) v(i) = f(r.impacts[i]);
  return a;
}
/// One 3-vector per impact, shape (n, 3).
template <typename F>
py::array_t<double> per_impact3(const SimResult& r, F f) {
  py::array_t<double> a({static_cast<py::ssize_t>(r.impacts.size()), py::ssize_t(3)});
  auto v = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < r.impacts.size(); ++i) {
    const Vec3 x = f(r.impacts[i]);
    for (int j = 0; j < 3; ++j) v(i, j) = x[j];
  }
  return a;
}
template <typename F>
py::array_t<int> per_impact_int(const SimResult& r, F f) {
  py::array_t<int> a(static_cast<py::ssize_t>(r.impacts.size()));
  auto v = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < r.impacts.size(); ++i) v(i) = f(r.impacts[i]);
  return a;
}

/// Impacts of a running simulation, read from Python while C++ runs (the progress bar).
struct RunProgress {
  std::atomic<long> impacts{0};
};
/// A recorder that only counts impacts (trace rows are dropped).
class ProgressRecorder final : public sim::Recorder {
 public:
  explicit ProgressRecorder(RunProgress& p) : p_(p) {}
  void row(const sim::TraceRow&) override {}
  void impact(const ImpactOutcome&) override { p_.impacts.fetch_add(1, std::memory_order_relaxed); }

 private:
  RunProgress& p_;
};

/// One identified coefficient as a dict.
py::dict parameter_dict(const estimation::IdentifiedParameter& p) {
  py::dict d;
  d["value"] = p.value;
  d["sd"] = p.sd;
  d["identified"] = p.identified;
  d["evidence"] = p.evidence;
  return d;
}

/// sim::result_detail as plain Python data (docs/python.md, "The result report").
py::dict detail_dict(const SimResult& r, const std::vector<std::string>& joint_names) {
  const sim::ResultDetail d = sim::result_detail(r);
  py::dict out;
  out["p95_error"] = d.p95_error;
  out["p95_exact"] = d.p95_exact;
  out["identifying"] = d.identifying;
  if (d.identifying) {
    const estimation::ModelEstimate& m = d.identification;
    py::dict id;
    id["kd"] = parameter_dict(m.drag);
    id["kl"] = parameter_dict(m.lift);
    id["e"] = parameter_dict(m.restitution);
    id["kp"] = parameter_dict(m.tangential);
    id["model_kd"] = m.model_kd;
    id["model_kl"] = m.model_kl;
    id["model_e"] = m.model_e;
    id["model_kp"] = m.model_kp;
    id["flights_fitted"] = m.flights_fitted;
    id["impacts_fitted"] = m.impacts_fitted;
    id["updates"] = m.updates;
    out["identification"] = id;
  } else {
    out["identification"] = py::none();
  }
  const sim::TimingSummary& t = d.timing;
  py::dict timing;
  timing["decisions"] = t.decisions;
  timing["chosen"] = t.chosen;
  timing["fixed"] = t.fixed;
  timing["checked"] = t.checked;
  timing["unconverged"] = t.unconverged;
  timing["infeasible"] = t.infeasible;
  timing["interval_min"] = t.interval_min;
  timing["interval_max"] = t.interval_max;
  timing["tempo_deviation_max"] = t.tempo_deviation_max;
  timing["joint_speed_ratio_max"] = t.joint_speed_ratio_max;
  timing["time_us_mean"] = t.time_us_mean;
  out["timing"] = timing;
  py::list binding;
  for (const sim::BindingJoint& b : d.binding) {
    py::dict x;
    x["impact"] = b.impact;
    x["limit"] = juggling::to_string(b.limit);
    x["joint"] = b.joint;
    x["joint_name"] = b.joint >= 0 && static_cast<std::size_t>(b.joint) < joint_names.size()
                          ? py::object(py::str(joint_names[static_cast<std::size_t>(b.joint)]))
                          : py::object(py::none());
    x["ratio"] = b.ratio;
    binding.append(x);
  }
  out["binding"] = binding;
  return out;
}

}  // namespace

void bind_sim(py::module_& m) {
  status_enum(m, "SimStatus", "Outcome of a simulated run (juggler::sim::SimStatus).",
              sim::kSimStatusNames);
  py::enum_<sim::PaddleMode>(m, "PaddleMode", "How the paddles move: kinematic (exactly as planned) or robot (CLIK).")
      .value("kinematic", sim::PaddleMode::kKinematic)
      .value("robot", sim::PaddleMode::kRobot);
  py::enum_<sim::DropReason>(m, "DropReason")
      .value("none", sim::DropReason::kNone)
      .value("floor", sim::DropReason::kFloor)
      .value("missed", sim::DropReason::kMissed);
  py::enum_<sim::JointInterpolation>(m, "JointInterpolation", "Joint motion between ticks (robot mode).")
      .value("linear", sim::JointInterpolation::kLinear)
      .value("cubic", sim::JointInterpolation::kCubic);

  py::class_<Scenario>(m, "Scenario",
                       "Everything one run needs (include/juggler/config/scenario.h has the YAML format). Load one "
                       "with load_scenario or parse_scenario; the fields below are the ones run_scenario's flags "
                       "change.")
      .def_readwrite("name", &Scenario::name, "RESULT line and output file names")
      .def_readwrite("initial", &Scenario::initial, "initial ball state at t = 0 (world frame)")
      .def_readwrite("mode", &Scenario::mode, "PaddleMode")
      .def_readwrite("output_dir", &Scenario::output_dir, "the output folder run_with_outputs and run_scenario write ('' = none; juggler.run writes no files)")
      .def_property(
          "interpolation", [](const Scenario& s) { return s.robot_paddles.interpolation; },
          [](Scenario& s, sim::JointInterpolation i) { s.robot_paddles.interpolation = i; },
          "robot mode: joint motion between ticks")
      .def_property(
          "position_sigma", [](const Scenario& s) { return s.sensor.position_sigma; },
          [](Scenario& s, double x) { s.sensor.position_sigma = x; }, "state sensor noise, m")
      .def_property(
          "velocity_sigma", [](const Scenario& s) { return s.sensor.velocity_sigma; },
          [](Scenario& s, double x) { s.sensor.velocity_sigma = x; }, "state sensor noise, m/s")
      .def_property(
          "urdf",
          [](const Scenario& s) { return s.robot.parts.empty() ? std::string() : s.robot.parts[0].urdf_path; },
          [](Scenario& s, const std::string& p) {
            if (s.robot.parts.empty())
              throw std::invalid_argument("Scenario.urdf = " + p + ": the scenario has no robot part");
            s.robot.parts[0].urdf_path = p;
          },
          "robot mode: the first part's URDF file")
      .def_property_readonly("max_impacts", [](const Scenario& s) { return s.options.max_impacts; }, "simulator.max_impacts (0: the schedule's count)")
      .def_property_readonly(
          "scheduled_impacts",
          [](const Scenario& s) {
            const int n = s.loop.schedule.impacts();
            return s.options.max_impacts > 0 && (n <= 0 || s.options.max_impacts < n) ? s.options.max_impacts : n;
          },
          "impacts the schedule or pattern asks for (capped by simulator.max_impacts; 0: until stopped)")
      .def("validate", &Scenario::validate, "Raises ValueError naming the bad field.");

  m.def("load_scenario", &sim::load_scenario, py::arg("path"),
        "Parse a scenario file. RuntimeError naming the file and the bad key; ValueError from the values' "
        "validation (the C++ messages).");
  m.def("parse_scenario", &sim::parse_scenario, py::arg("yaml_text"), py::arg("base_dir") = ".",
        py::arg("origin") = "<string>", "The same from YAML text; relative paths resolve against base_dir.");

  py::class_<SimResult>(m, "SimResult",
                        "Outcome of a run. Per-impact arrays cover SimResult.impacts (every impact unless the "
                        "scenario's simulator.keep_impacts limits them), oldest first; world frame, SI units.")
      .def_readonly("status", &SimResult::status, "SimStatus of the run (0 ok, > 0 degraded, < 0 failure)")
      .def_readonly("mode", &SimResult::mode, "how the paddles moved")
      .def_readonly("drop", &SimResult::drop, "DropReason: none, floor or missed")
      .def_readonly("message", &SimResult::message, "what ended the run, in words")
      .def_readonly("scheduled_impacts", &SimResult::scheduled_impacts, "impacts the schedule asked for")
      .def_readonly("impact_count", &SimResult::impact_count, "impacts that happened")
      .def_readonly("drops", &SimResult::drops, "0 or 1 (a drop ends the run)")
      .def_readonly("mean_error", &SimResult::mean_error, "m, over every impact")
      .def_readonly("max_error", &SimResult::max_error, "m, over every impact")
      .def_readonly("sim_time", &SimResult::sim_time, "s simulated")
      .def_readonly("wall_time", &SimResult::wall_time, "s of wall clock")
      .def_readonly("ticks", &SimResult::ticks, "simulator ticks (of SimOptions.dt)")
      .def_readonly("max_tracking_error", &SimResult::max_tracking_error, "m (robot mode)")
      .def_readonly("replans", &SimResult::replans, "re-plans during flights, in all")
      .def_property_readonly(
          "errors",
          [](const SimResult& r) {
            py::array_t<double> a(static_cast<py::ssize_t>(r.errors.size()));
            std::copy(r.errors.begin(), r.errors.end(), a.mutable_data());
            return a;
          },
          "m per impact: |actual - expected impact point| (docs/model.md section 7)")
      .def_property_readonly("impact_index", [](const SimResult& r) {
        return per_impact_int(r, [](const ImpactOutcome& i) { return i.index; }); }, "1-based")
      .def_property_readonly("impact_paddle", [](const SimResult& r) {
        return per_impact_int(r, [](const ImpactOutcome& i) { return i.paddle; }); }, "0 right, 1 left")
      .def_property_readonly("impact_planned_paddle", [](const SimResult& r) {
        return per_impact_int(r, [](const ImpactOutcome& i) { return i.planned_paddle; }); }, "0 right, 1 left: the paddle the plan chose")
      .def_property_readonly("impact_time", [](const SimResult& r) {
        return per_impact(r, [](const ImpactOutcome& i) { return i.time; }); }, "s, the contact instant")
      .def_property_readonly("impact_planned_time", [](const SimResult& r) {
        return per_impact(r, [](const ImpactOutcome& i) { return i.planned_time; }); }, "s")
      .def_property_readonly("impact_error", [](const SimResult& r) {
        return per_impact(r, [](const ImpactOutcome& i) { return i.error; }); }, "m")
      .def_property_readonly("impact_plan_error", [](const SimResult& r) {
        return per_impact(r, [](const ImpactOutcome& i) { return i.plan_error; }); }, "m")
      .def_property_readonly("impact_paddle_speed", [](const SimResult& r) {
        return per_impact(r, [](const ImpactOutcome& i) { return i.paddle_speed; }); }, "m/s")
      .def_property_readonly("impact_planned_paddle_speed", [](const SimResult& r) {
        return per_impact(r, [](const ImpactOutcome& i) { return i.planned_paddle_speed; }); }, "m/s")
      .def_property_readonly("impact_point", [](const SimResult& r) {
        return per_impact3(r, [](const ImpactOutcome& i) { return i.point; }); }, "(n, 3) m, ball centre at contact")
      .def_property_readonly("impact_planned_point", [](const SimResult& r) {
        return per_impact3(r, [](const ImpactOutcome& i) { return i.planned_point; }); }, "(n, 3) m")
      .def_property_readonly("impact_expected", [](const SimResult& r) {
        return per_impact3(r, [](const ImpactOutcome& i) { return i.expected; }); }, "(n, 3) m")
      .def_property_readonly("impact_target", [](const SimResult& r) {
        return per_impact3(r, [](const ImpactOutcome& i) { return i.target; }); }, "(n, 3) m")
      .def_property_readonly("impact_v_minus", [](const SimResult& r) {
        return per_impact3(r, [](const ImpactOutcome& i) { return i.v_minus; }); }, "(n, 3) m/s")
      .def_property_readonly("impact_v_plus", [](const SimResult& r) {
        return per_impact3(r, [](const ImpactOutcome& i) { return i.v_plus; }); }, "(n, 3) m/s")
      .def("result_line", [](const SimResult& r, const std::string& name) { return sim::result_line(name, r); },
           py::arg("name"), "The RESULT line run_scenario prints.")
      .def_property_readonly("p95_error", [](const SimResult& r) { return sim::result_detail(r).p95_error; },
                             "m, 95th percentile of the impact errors (numpy's default quantile when every "
                             "impact is kept; else the whole-run histogram's, docs/soak.md)")
      .def_readonly("identifying", &SimResult::identifying, "the run identified its model (docs/identification.md)")
      .def_readonly("model_updates", &SimResult::model_updates, "changes of the planner's model")
      .def_property_readonly(
          "impact_interval", [](const SimResult& r) {
            return per_impact(r, [](const ImpactOutcome& i) { return i.timing.interval; }); },
          "s, the outgoing interval the timing planned at each impact (0: no decision, docs/timing.md)")
      .def("detail", [](const SimResult& r, const std::vector<std::string>& joint_names) {
             return detail_dict(r, joint_names); },
           py::arg("joint_names") = std::vector<std::string>(),
           "The figures of the RESULT <name>_detail line as a dict: p95_error (m) and p95_exact; "
           "identifying and identification (None, or kd / kl / e / kp as {value, sd, identified, evidence} "
           "and the planner's model_kd ...); timing (decisions, chosen, fixed, checked, unconverged, "
           "infeasible, interval_min / interval_max (s), tempo_deviation_max (s), joint_speed_ratio_max, "
           "time_us_mean); binding: per infeasible plan {impact, limit, joint, joint_name, ratio}.")
      .def("result_detail_line", [](const SimResult& r, const std::string& name,
                                    const std::vector<std::string>& joint_names) {
             return sim::result_detail_line(name, r, joint_names); },
           py::arg("name"), py::arg("joint_names") = std::vector<std::string>(),
           "The RESULT <name>_detail line run_scenario prints after its RESULT line.");

  m.def(
      "run",
      [](const Scenario& s) {
        SimResult r;
        {
          py::gil_scoped_release nogil;
          r = sim::run(s);
        }
        return r;
      },
      py::arg("scenario"),
      "Assemble the scenario's simulator and run it from scenario.initial (no traces are written). "
      "Setup errors raise (ValueError / RuntimeError with the C++ messages); the run itself reports through "
      "SimResult.status. Releases the GIL.");
  py::class_<RunProgress>(m, "RunProgress", "Impact counter of a running run_with_progress (thread-safe).")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_property_readonly("impacts", [](const RunProgress& p) { return p.impacts.load(); }, "impacts so far");
  m.def(
      "run_with_progress",
      [](const Scenario& s, RunProgress& p) {
        ProgressRecorder rec(p);
        SimResult r;
        {
          py::gil_scoped_release nogil;
          r = sim::run(s, &rec);
        }
        return r;
      },
      py::arg("scenario"), py::arg("progress"),
      "As run, counting impacts into progress.impacts as they happen (read it from another thread). "
      "Releases the GIL.");
  m.def("result_line", &sim::result_line, py::arg("name"), py::arg("result"), "The RESULT line run_scenario prints.");
  m.def("result_detail_line", &sim::result_detail_line, py::arg("name"), py::arg("result"),
        py::arg("joint_names") = std::vector<std::string>(),
        "The RESULT <name>_detail line run_scenario prints: p95 error, identified model with sd, timing "
        "decisions, the joint that binds in each infeasible plan (joint_names: RunOutputs.joint_names).");

  py::class_<sim::RunOutputs>(m, "RunOutputs",
                              "What run_with_outputs ran and wrote (include/juggler/replay/outputs.h).")
      .def_readonly("result", &sim::RunOutputs::result, "the SimResult")
      .def_readonly("joint_names", &sim::RunOutputs::joint_names, "the robot's joints (robot mode)")
      .def_readonly("dir", &sim::RunOutputs::dir, "the folder written ('' = none)")
      .def_readonly("notes", &sim::RunOutputs::notes, "what was written where, one line each")
      .def_readonly("replay_html", &sim::RunOutputs::replay_html, "the replay page ('' = not written)")
      .def("detail", [](const sim::RunOutputs& o) { return detail_dict(o.result, o.joint_names); },
           "result.detail(joint_names) with the robot's joint names.")
      .def("result_detail_line", [](const sim::RunOutputs& o, const std::string& name) {
             return sim::result_detail_line(name, o.result, o.joint_names); },
           py::arg("name"), "The RESULT <name>_detail line, joints named.");
  m.def(
      "run_with_outputs",
      [](const Scenario& s, const std::string& output_dir, bool figures, bool replay, const std::string& viewer_dir,
         bool require_replay, bool allow_outside_output) {
        sim::RunOutputOptions o;
        o.output_dir = output_dir;
        o.figures = figures;
        o.replay = replay;
        o.viewer_dir = viewer_dir;
        o.require_replay = require_replay;
        o.allow_outside_output = allow_outside_output;
        py::gil_scoped_release nogil;
        return sim::run_with_outputs(s, o);
      },
      py::arg("scenario"), py::arg("output_dir") = std::string(), py::arg("figures") = true,
      py::arg("replay") = true, py::arg("viewer_dir") = std::string(), py::arg("require_replay") = false,
      py::arg("allow_outside_output") = false,
      "Run the scenario and write the outputs it asks for, as run_scenario does: in output_dir, or the "
      "scenario's output_dir when '' (nothing when both are ''), the CSV traces and summary, the gnuplot "
      "figures (figures=True; a missing gnuplot is a note) and the browser replay (replay=True, from "
      "viewer_dir or the default viewer folder; require_replay=True raises RuntimeError when it cannot be "
      "written). The folder is written whole or not at all; one outside the working folder is refused unless "
      "allow_outside_output (docs/bad_input.md, \"Outputs\"). Returns RunOutputs. Releases the GIL.");
  m.def("data_file", &sim::data_file, py::arg("relative"),
        "A shipped data file (e.g. 'scenarios/case1.yaml'): RuntimeError listing the places searched.");
}

}  // namespace juggler::python
