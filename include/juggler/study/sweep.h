#pragma once
// Monte-Carlo sweeps (docs/sweep.md): one scenario run many times, some of its
// YAML values drawn per sample, on all cores, deterministic for a seed whatever the
// number of threads.
//
//   sim::SweepSpec spec;
//   spec.scenario_path = "examples/scenarios/soak_alternating_camera.yaml";
//   spec.vary = {sim::parse_sweep_parameter("world.rebound.restitution=scale:0.85:1.15"),
//                sim::parse_sweep_parameter("world.ball.drag_scale=uniform:0.7:1.3")};
//   spec.samples = 200; spec.seed = 1; spec.impacts = 500;
//   spec.validate();                                     // throws naming the bad field / parameter
//   std::vector<sim::SweepRow> rows = sim::run_sweep(spec, 0);   // 0: all cores
//   sim::SweepSummary sum = sim::summarize_sweep(spec, rows);    // survival curve, bins, envelope
//   sim::write_sweep_csv(file, spec, rows);
//
// Parameters (parse_sweep_parameter): PATH=SPEC, PATH a dotted YAML key of the scenario
// schema (docs/scenario_keys.md) holding a number, SPEC one of
//   uniform:LO:HI     a value drawn uniformly in [LO, HI)
//   normal:MEAN:SD    a value drawn from N(MEAN, SD^2)
//   grid:V1,V2,...    the listed values (see "Grids" below)
//   scale:LO:HI       relative uniform: a factor in [LO, HI) times the scenario's value
//   scale_normal:MEAN:SD, scale_grid:F1,F2,...   relative normal, relative grid (factors)
// A path absent from the YAML is created; a relative parameter at an absent path takes the
// scenario's effective value there (docs/sweep.md: e.g. world.rebound.restitution is the
// planner's restitution the world copies, world.ball.drag_scale is 1).
//
// Random numbers (docs/sweep.md): counter-based, no generator state: the draw of parameter
// i in sample k is a function of (seed, k, i) only (splitmix64 hashes), and the sample's
// sensor noise seed (sensor.seed: the state sensor's and the camera's) of (seed, k). Grids:
// the grid parameters form a full factorial, sample k takes cell k mod (product of the grid
// sizes), the first grid parameter varying fastest. So a sample's row does not depend on
// the thread that ran it, nor on the order: run_sweep is deterministic whatever `threads`.
//
// Setup is heavy (a robot, an estimator per sample): this header only declares; the code is
// in src/study/sweep.cpp.
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include <juggler/config/scenario.h>

namespace juggler::sim {

/// The caps of a sweep's counts (docs/sweep.md, "Limits"): rows are kept in memory (about
/// 300 bytes each plus the parameters), and each thread runs a simulator.
constexpr int kMaxSweepSamples = 100000;
constexpr int kMaxSweepThreads = 256;

/// One varied value of the scenario.
struct SweepParameter {
  enum Kind : int { kUniform = 0, kNormal = 1, kGrid = 2 };
  std::string path;             ///< dotted YAML key, e.g. world.rebound.restitution
  Kind kind = kUniform;
  double lo = 0.0, hi = 1.0;    ///< kUniform: [lo, hi), lo < hi
  double mean = 0.0, sd = 0.0;  ///< kNormal: sd >= 0
  std::vector<double> values;   ///< kGrid: at least one value
  /// The drawn number is a factor times the scenario's own (or effective) value at path.
  bool relative = false;
  /// Throws std::invalid_argument naming the parameter and the bad field.
  void validate() const;
};

/// Parses "PATH=SPEC" (see the file comment). Throws std::invalid_argument naming what is
/// wrong (the path, the kind, the number).
SweepParameter parse_sweep_parameter(const std::string& text);
/// The inverse: "PATH=SPEC" (numbers with 17 digits: parse_sweep_parameter gives it back).
std::string to_string(const SweepParameter& p);

struct SweepSpec {
  /// The scenario: a file, or YAML text (scenario_yaml non-empty) whose relative paths
  /// resolve against base_dir.
  std::string scenario_path;
  std::string scenario_yaml;
  std::string base_dir = ".";
  std::vector<SweepParameter> vary;  ///< may be empty: then only the noise seeds vary
  int samples = 10;                  ///< in [1, kMaxSweepSamples]
  std::uint64_t seed = 1;
  /// Impacts per sample (at most 1e6): 0 = the scenario's; more than the scenario's stretches its pattern
  /// (or a previous-impact schedule's last interval), fewer stops the run there.
  int impacts = 0;
  bool kinematic = false;            ///< override paddles: kinematic (no robot: much faster)
  /// The envelope's N (summarize_sweep): a sample survived if it made >= survive impacts;
  /// 0 = every sample's scheduled impact count.
  int survive = 0;
  /// Throws std::invalid_argument naming the field (samples, impacts, survive, vary[i] and
  /// its path, a duplicate path, a reserved path such as sensor.seed), after checking that
  /// the scenario parses and that each parameter's path takes its bounds (the ends of a
  /// uniform range, every grid value, a normal's mean) in the scenario's schema.
  void validate() const;
};

/// One sample's row: its draws and its run's figures. Built in one place (sweep.cpp's
/// record function), from which sweep_columns, sweep_fields and the CSV all come.
struct SweepRow {
  int sample = 0;
  std::uint64_t sensor_seed = 0;
  std::vector<double> values;  ///< per parameter: the value the run used at its path
  std::vector<double> draws;   ///< per parameter: the drawn number (the factor when relative)
  std::string status = "setup_error";  ///< sim::to_string(SimStatus), or "setup_error"
  std::string message;         ///< what ended the run (or the setup error), in words
  int impacts = 0;             ///< impacts that happened (= before the first drop)
  int scheduled_impacts = 0;   ///< impacts the sample was asked for
  int drops = 0;
  std::string drop_reason = "none";
  double mean_error_mm = 0.0, p50_error_mm = 0.0, p95_error_mm = 0.0, max_error_mm = 0.0;
  double worst_window_p95_mm = 0.0;  ///< the largest p95 of a 100-impact window (0: none complete)
  long non_finite_errors = 0;
  long envelope_exits = 0;     ///< SimResult::counts.total()
  double sim_time_s = 0.0;
  // Online identification (docs/identification.md): 1 when the sample identifies; the
  // identified k_d and e against the sample's world (in %, NaN when not identifying).
  int identifying = 0, kd_identified = 0, e_identified = 0;
  double kd_error_pct = std::numeric_limits<double>::quiet_NaN();
  double e_error_pct = std::numeric_limits<double>::quiet_NaN();
  int model_updates = 0;       ///< changes of the planner's model
  double wall_s = 0.0;         ///< the only field that differs between two runs of a sweep
};

/// The CSV's and the Python table's columns, in order: sample, sensor_seed, then per
/// parameter <path> (the value used) and <path>_draw (the drawn number: the factor of a
/// relative parameter, the value itself otherwise), then the run's figures (docs/sweep.md).
std::vector<std::string> sweep_columns(const SweepSpec& spec);
/// The row's fields as text, in the order of sweep_columns (numbers with up to 17 digits).
std::vector<std::string> sweep_fields(const SweepRow& row);

/// Sample `sample`'s scenario, as the run gets it: the draws applied, sensor seeds set, no
/// output folder, the impact count and the kinematic override applied. values/draws (when
/// given) receive the row's values and draws, sensor_seed its seed. Throws on setup errors
/// (naming the parameter).
Scenario sweep_sample_scenario(const SweepSpec& spec, int sample, std::vector<double>* values = nullptr,
                               std::vector<double>* draws = nullptr, std::uint64_t* sensor_seed = nullptr);

/// Runs one sample: pure and thread-safe (the row is a function of spec and sample). A
/// sample whose setup throws gives a row with status "setup_error" and the message.
SweepRow run_sweep_sample(const SweepSpec& spec, int sample);

/// The rows of `samples` (indices), serially, the scenario read once for all of them
/// (juggler.sweep's Dask tasks, python/juggler/sweep.py): each row equals run_sweep_sample's.
std::vector<SweepRow> run_sweep_samples(const SweepSpec& spec, const std::vector<int>& samples);

/// Called after each sample (under a lock, from the worker threads; done counts rows so far).
using SweepProgress = std::function<void(const SweepRow& row, int done)>;
/// Every sample, on `threads` std::threads (<= 0: all cores; at most kMaxSweepThreads), rows in
/// sample order. Reads and parses the scenario once: every sample starts from a copy.
/// Validates the spec first (throws std::invalid_argument, also for threads outside
/// more than kMaxSweepThreads); a thread that cannot be started throws std::runtime_error after
/// the started ones joined. Deterministic whatever threads.
std::vector<SweepRow> run_sweep(const SweepSpec& spec, int threads, const SweepProgress& progress = {});

// ---- summary ----------------------------------------------------------------------------
/// survival[n] = fraction of rows with impacts >= n, n = 0..impacts (so survival[0] = 1).
std::vector<double> survival_curve(const std::vector<SweepRow>& rows, int impacts);

/// One bin of a parameter's values (equal widths over the values the sweep drew, or one
/// bin per grid value).
struct SweepBin {
  double lo = 0.0, hi = 0.0;   ///< values in [lo, hi) ([lo, hi] for the last)
  int count = 0, survived = 0; ///< samples in the bin, those that survived
  double survival = 0.0;       ///< survived / count (0 when empty)
  double p95_median_mm = 0.0;  ///< median of the samples' p95 errors (NaN when empty)
  double p95_max_mm = 0.0;     ///< the largest (NaN when empty)
};

/// Per varied parameter: the bins and its envelope (docs/sweep.md): the widest interval
/// [envelope_lo, envelope_hi] of the drawn values that holds no sample that failed to
/// survive, whatever the other parameters were (the longest run of surviving samples in
/// the order of this parameter's values; ties: the widest).
struct SweepParameterSummary {
  std::string path;
  std::vector<SweepBin> bins;
  double min = 0.0, max = 0.0;   ///< the values drawn
  bool envelope_found = false;   ///< false: no sample survived
  double envelope_lo = 0.0, envelope_hi = 0.0;
  int envelope_samples = 0;      ///< samples in it (all survived)
  bool envelope_is_full = false; ///< every sample survived: the envelope is the whole range
};

struct SweepSummary {
  int samples = 0;
  int survive = 0;               ///< the N of "survived N impacts"
  int survived = 0;              ///< rows with impacts >= survive
  int setup_errors = 0;
  int max_impacts = 0;           ///< the largest scheduled count (the survival curve's length - 1)
  std::vector<double> survival;  ///< survival_curve(rows, max_impacts)
  double p95_median_mm = 0.0;    ///< median over the rows of p95_error_mm (rows with >= 1 impact; NaN: none)
  std::vector<SweepParameterSummary> parameters;
};
SweepSummary summarize_sweep(const SweepSpec& spec, const std::vector<SweepRow>& rows, int bins = 10);

/// The envelope in words, one line per parameter (docs/sweep.md).
std::string envelope_text(const SweepSummary& summary);

/// sweep.csv: a header of sweep_columns(spec), one row per sample (text fields quoted).
void write_sweep_csv(std::ostream& out, const SweepSpec& spec, const std::vector<SweepRow>& rows);
/// survival.csv: impacts,survival (n = 0..max_impacts).
void write_survival_csv(std::ostream& out, const SweepSummary& summary);
/// bins_<i>.csv: lo,hi,count,survived,survival,p95_median_mm,p95_max_mm of parameter i.
void write_bins_csv(std::ostream& out, const SweepParameterSummary& parameter);

}  // namespace juggler::sim
