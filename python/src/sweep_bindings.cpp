// The Monte-Carlo sweep of include/juggler/study/sweep.h (docs/sweep.md) in the juggler
// Python module (docs/python.md): the spec, one sample (pure and thread-safe: the unit of
// work of juggler.sweep's Dask tasks, python/juggler/sweep.py), the threaded C++ run_sweep
// and the table's columns and fields, each released from the GIL while C++ runs.
#include "bindings.h"

#include <string>
#include <vector>

#include <juggler/study/sweep.h>

namespace juggler::python {

void bind_sweep(py::module_& m) {
  using sim::SweepParameter;
  using sim::SweepRow;
  using sim::SweepSpec;

  py::class_<SweepParameter>(m, "SweepParameter",
                             "One varied value of a sweep: PATH=SPEC (study/sweep.h), PATH a dotted YAML key of the "
                             "scenario, SPEC uniform:LO:HI, normal:MEAN:SD, grid:V1,V2,..., scale:LO:HI, "
                             "scale_normal:MEAN:SD or scale_grid:F1,F2,... (scale: factors of the scenario's value).")
      .def_static("parse", &sim::parse_sweep_parameter, py::arg("text"),
                  "Parse PATH=SPEC; ValueError naming what is wrong.")
      .def_readonly("path", &SweepParameter::path, "dotted YAML key, e.g. world.rebound.restitution")
      .def_readonly("relative", &SweepParameter::relative, "The drawn number is a factor times the scenario's own (or effective) value at path.")
      .def("__str__", [](const SweepParameter& p) { return sim::to_string(p); });

  py::class_<SweepSpec>(m, "SweepSpec",
                        "A sweep: the scenario (a file, or YAML text with base_dir for its relative paths), the "
                        "varied values, samples, seed, impacts per sample (0: the scenario's) and the kinematic "
                        "override. Rows are deterministic per seed: sample k's draws are a function of (seed, k).")
      .def(py::init([](const std::string& path, const std::string& yaml, const std::string& base_dir,
                       const std::vector<std::string>& vary, int samples, std::uint64_t seed, int impacts,
                       bool kinematic, int survive) {
             SweepSpec s;
             s.scenario_path = path;
             s.scenario_yaml = yaml;
             s.base_dir = base_dir;
             for (const auto& v : vary) s.vary.push_back(sim::parse_sweep_parameter(v));
             s.samples = samples;
             s.seed = seed;
             s.impacts = impacts;
             s.kinematic = kinematic;
             s.survive = survive;
             return s;
           }),
           py::arg("scenario_path") = "", py::arg("scenario_yaml") = "", py::arg("base_dir") = ".",
           py::arg("vary") = std::vector<std::string>(), py::arg("samples") = 10, py::arg("seed") = 1,
           py::arg("impacts") = 0, py::arg("kinematic") = false, py::arg("survive") = 0,
           "vary: PATH=SPEC strings. ValueError on a bad parameter; validate() checks the rest.")
      .def_readonly("scenario_path", &SweepSpec::scenario_path, "The scenario: a file, or YAML text (scenario_yaml non-empty) whose relative paths resolve against base_dir.")
      .def_readonly("scenario_yaml", &SweepSpec::scenario_yaml, "the scenario as YAML text ('' = read scenario_path)")
      .def_readonly("base_dir", &SweepSpec::base_dir, "folder the relative paths of scenario_yaml resolve against")
      .def_readonly("samples", &SweepSpec::samples, "in [1, kMaxSweepSamples]")
      .def_readonly("seed", &SweepSpec::seed, "the sweep's seed: sample k draws from (seed, k) alone")
      .def_readonly("impacts", &SweepSpec::impacts, "Impacts per sample (at most 1e6): 0 = the scenario's; more than the scenario's stretches its pattern (or a previous-impact schedule's last interval), fewer stops the run there.")
      .def_readonly("kinematic", &SweepSpec::kinematic, "override paddles: kinematic (no robot: much faster)")
      .def_property_readonly("vary",
                             [](const SweepSpec& s) {
                               std::vector<std::string> v;
                               for (const auto& p : s.vary) v.push_back(sim::to_string(p));
                               return v;
                             },
                             "the parameters varied, as PATH=SPEC texts")
      .def("validate", &SweepSpec::validate,
           "ValueError naming the field (samples, impacts, vary[i] and its path ...), after parsing the scenario.")
      .def("columns", &sim::sweep_columns, "The table's columns, in order (sweep_columns).");

  py::class_<SweepRow>(m, "SweepRow", "One sample's row (sim::SweepRow); fields() in the order of columns().")
      .def_readonly("sample", &SweepRow::sample, "0-based sample index")
      .def_readonly("sensor_seed", &SweepRow::sensor_seed, "the sensor's seed of this sample")
      .def_readonly("values", &SweepRow::values, "per parameter, the value the run used")
      .def_readonly("draws", &SweepRow::draws, "per parameter, the drawn number (the factor when relative)")
      .def_readonly("status", &SweepRow::status, "sim::to_string(SimStatus), or \"setup_error\"")
      .def_readonly("message", &SweepRow::message, "what ended the run (or the setup error), in words")
      .def_readonly("impacts", &SweepRow::impacts, "impacts that happened (= before the first drop)")
      .def_readonly("p95_error_mm", &SweepRow::p95_error_mm, "mm")
      .def_readonly("wall_s", &SweepRow::wall_s, "s, the only field that differs between runs")
      .def("fields", &sim::sweep_fields, "The row as text in column order (numbers with up to 17 digits).");

  m.def(
      "run_sweep_sample",
      [](const SweepSpec& spec, int sample) {
        if (sample < 0 || sample >= spec.samples)
          throw std::invalid_argument("run_sweep_sample sample = " + std::to_string(sample) + ": expected [0, " +
                                      std::to_string(spec.samples) + ")");
        py::gil_scoped_release nogil;
        return sim::run_sweep_sample(spec, sample);
      },
      py::arg("spec"), py::arg("sample"),
      "Run sample `sample` of the sweep: its row (a setup error gives status 'setup_error' and the message). "
      "Pure and thread-safe. Releases the GIL.");
  m.def(
      "run_sweep_fields",
      [](const SweepSpec& spec, const std::vector<int>& samples) {
        std::vector<std::vector<std::string>> out;
        out.reserve(samples.size());
        for (const int k : samples)
          if (k < 0 || k >= spec.samples)
            throw std::invalid_argument("run_sweep_fields sample = " + std::to_string(k) + ": expected [0, " +
                                        std::to_string(spec.samples) + ")");
        py::gil_scoped_release nogil;
        for (const sim::SweepRow& r : sim::run_sweep_samples(spec, samples)) out.push_back(sim::sweep_fields(r));
        return out;
      },
      py::arg("spec"), py::arg("samples"),
      "A batch of samples, serially, the scenario read once: each row's fields (text, column order). Releases "
      "the GIL.");
  m.def(
      "run_sweep",
      [](const SweepSpec& spec, int threads) {
        py::gil_scoped_release nogil;
        return sim::run_sweep(spec, threads);
      },
      py::arg("spec"), py::arg("threads") = 0,
      "Every sample on `threads` C++ threads (<= 0: all cores; more than 256 raises ValueError), rows in sample "
      "order; validates the spec first. Releases the GIL.");
}

}  // namespace juggler::python
