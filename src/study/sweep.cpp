// Monte-Carlo sweeps (see include/juggler/study/sweep.h and docs/sweep.md).
#include "juggler/study/sweep.h"

#include <juggler/core/file_io.h>
#include <juggler/viz/text.h>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <utility>

#include "juggler/sim/error_windows.h"
#include "../config/scenario_schema.h"

namespace juggler::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The caps of the counts a user sets (docs/sweep.md, "Limits"): they bound a sweep's
// memory (a row per sample, a schedule of up to kMaxImpacts intervals per running sample)
// and its threads.
constexpr int kMaxImpacts = 1000000;

// ---- random numbers: counter-based (docs/sweep.md) -------------------------------------
std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
/// The hash of (seed, sample, stream): stream 2i and 2i+1 are parameter i's, kSensorStream
/// the sensor seed's.
std::uint64_t counter_hash(std::uint64_t seed, std::uint64_t sample, std::uint64_t stream) {
  return splitmix64(splitmix64(splitmix64(seed) ^ sample) ^ stream);
}
constexpr std::uint64_t kSensorStream = ~0ull;
/// [0, 1) with 53 random bits.
double unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// ---- text ------------------------------------------------------------------------------
/// The shortest decimal form that reads back as the same double.
std::string number_text(double v) { return viz::number_text(v); }  // the writers' one form

/// Six significant digits, for people.
std::string short_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

bool parse_number(const std::string& s, double& out) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s.front())) || std::isspace(static_cast<unsigned char>(s.back())))
    return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = s.find(sep, start);
    out.push_back(s.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) return out;
    start = pos + 1;
  }
}

/// Throws naming the path unless it is dotted keys of letters, digits and '_'.
void check_path(const std::string& path) {
  const auto bad = [&](const std::string& why) {
    throw std::invalid_argument("sweep parameter path '" + path + "': " + why +
                                " (expected dotted YAML keys of letters, digits and _, e.g. world.ball.drag_scale)");
  };
  if (path.empty()) bad("empty");
  for (const std::string& key : split(path, '.')) {
    if (key.empty()) bad("an empty key");
    for (const char ch : key)
      if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_')) bad(std::string("the character '") + ch + "'");
  }
}

const char* kind_name(const SweepParameter& p) {
  switch (p.kind) {
    case SweepParameter::kUniform: return p.relative ? "scale" : "uniform";
    case SweepParameter::kNormal: return p.relative ? "scale_normal" : "normal";
    case SweepParameter::kGrid: return p.relative ? "scale_grid" : "grid";
  }
  return "?";
}

// ---- the scenario's YAML ---------------------------------------------------------------
struct Source {
  std::string text, base_dir, origin;
};

Source read_source(const SweepSpec& spec) {
  if (!spec.scenario_yaml.empty())
    return {spec.scenario_yaml, spec.base_dir.empty() ? "." : spec.base_dir,
            spec.scenario_path.empty() ? "<sweep scenario>" : spec.scenario_path};
  if (spec.scenario_path.empty())
    throw std::invalid_argument("SweepSpec.scenario_path: empty (give a scenario file, or scenario_yaml)");
  // The scenario loader's reader and limit (docs/bad_input.md): a regular file, its size
  // checked before reading.
  std::string text;
  try {
    text = read_input_file(spec.scenario_path, kMaxScenarioFileBytes, "scenario file");
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(std::string("SweepSpec.scenario_path: ") + e.what());
  }
  const std::filesystem::path base = std::filesystem::path(spec.scenario_path).parent_path();
  return {std::move(text), base.empty() ? "." : base.string(), spec.scenario_path};
}

/// The sweep's scenario, read and parsed once (docs/sweep.md): every sample starts from a
/// copy of this tree and of this scenario, so a file edited mid-sweep changes nothing.
struct Prepared {
  Source src;
  YAML::Node root;  ///< the one document, checked (duplicate keys, node count)
  Scenario base;    ///< root parsed: the samples without parameters, the effective values
  /// yaml-cpp's nodes are not safe to read from two threads at once: copies are made
  /// under this lock, and each sample then works on its own copy.
  std::unique_ptr<std::mutex> lock = std::make_unique<std::mutex>();
};

/// Reads and parses the scenario (throws std::invalid_argument "SweepSpec.scenario_...:").
Prepared prepare(const SweepSpec& spec) {
  Prepared p;
  p.src = read_source(spec);
  const char* who = spec.scenario_yaml.empty() ? "SweepSpec.scenario_path: " : "SweepSpec.scenario_yaml: ";
  try {
    p.root = schema::load_document(p.src.text, p.src.origin);
    p.base = detail::parse_scenario_tree(p.root, p.src.base_dir, p.src.origin);
  } catch (const std::exception& e) {  // std::invalid_argument (values) or std::runtime_error (YAML)
    throw std::invalid_argument(who + std::string(e.what()));
  }
  return p;
}

/// Const lookup (never inserts): the child at key, or an invalid node.
YAML::Node child(const YAML::Node& n, const std::string& key) {
  if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  return n[key];
}

/// The node at a dotted path, or an undefined node when a key is absent.
YAML::Node find_path(const YAML::Node& root, const std::vector<std::string>& keys) {
  YAML::Node cur;
  cur.reset(root);
  for (const std::string& k : keys) {
    if (!cur.IsDefined() || !cur.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node next = child(cur, k);
    if (!next.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    cur.reset(next);
  }
  return cur;
}

/// Sets the value at a dotted path, creating the maps on the way.
void set_path(YAML::Node& root, const std::string& path, const std::vector<std::string>& keys, const YAML::Node& value) {
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  YAML::Node cur;
  cur.reset(root);
  std::string prefix;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (!cur.IsMap() && !cur.IsNull())
      throw std::invalid_argument("sweep parameter " + path + ": " + (prefix.empty() ? "the document" : prefix) +
                                  " is not a map");
    prefix += (prefix.empty() ? "" : ".") + keys[i];
    if (i + 1 == keys.size()) {
      cur[keys[i]] = value;
      return;
    }
    const YAML::Node existing = child(cur, keys[i]);
    if (!existing.IsDefined() || existing.IsNull()) cur[keys[i]] = YAML::Node(YAML::NodeType::Map);
    // (reset, not =: assigning to a node handle writes through; reset needs valid nodes)
    const YAML::Node next = child(cur, keys[i]);
    cur.reset(next);
  }
}

/// The numbers at a YAML node: one (a scalar) or several (a sequence); false otherwise.
bool yaml_numbers(const YAML::Node& n, std::vector<double>& out) {
  out.clear();
  const auto one = [&](const YAML::Node& s) {
    double v = 0.0;
    if (!s.IsScalar() || !parse_number(s.Scalar(), v)) return false;
    out.push_back(v);
    return true;
  };
  if (n.IsScalar()) return one(n);
  if (n.IsSequence() && n.size() > 0) {
    for (const YAML::Node& e : n)
      if (!one(e)) return false;
    return true;
  }
  return false;
}

/// The scenario's effective value at a path its YAML does not set (docs/sweep.md, "Relative
/// parameters"): the number the parsed scenario uses there, read by the schema's row of
/// that key (src/config/scenario_schema.cpp). False: no known value.
bool effective_value(const Scenario& s, const std::string& path, std::vector<double>& out) {
  for (const schema::Key& k : schema::keys())
    if (k.get && k.active(s) && k.path() == path) return k.get(s, out);
  return false;
}

/// Parameter i's drawn number in `sample` (the factor of a relative one); grid cells from
/// `cell`, the sample's index in the full factorial (consumed, first grid parameter fastest).
double draw(const SweepParameter& p, std::uint64_t seed, int sample, std::size_t i, std::uint64_t& cell) {
  switch (p.kind) {
    case SweepParameter::kGrid: {
      const std::uint64_t n = p.values.size();
      const double v = p.values[static_cast<std::size_t>(cell % n)];
      cell /= n;
      return v;
    }
    case SweepParameter::kNormal: {
      const double u1 = unit(counter_hash(seed, static_cast<std::uint64_t>(sample), 2 * i));
      const double u2 = unit(counter_hash(seed, static_cast<std::uint64_t>(sample), 2 * i + 1));
      return p.mean + p.sd * std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
    }
    case SweepParameter::kUniform:
    default: {
      const double u = unit(counter_hash(seed, static_cast<std::uint64_t>(sample), 2 * i));
      const double v = p.lo + (p.hi - p.lo) * u;
      return v < p.hi ? v : std::nextafter(p.hi, p.lo);  // [lo, hi) even after rounding
    }
  }
}

std::uint64_t grid_cells(const SweepSpec& spec) {
  std::uint64_t cells = 1;
  for (const SweepParameter& p : spec.vary)
    if (p.kind == SweepParameter::kGrid) cells *= std::max<std::uint64_t>(1, p.values.size());
  return cells;
}

std::vector<double> draws_of(const SweepSpec& spec, int sample) {
  std::uint64_t cell = static_cast<std::uint64_t>(sample) % grid_cells(spec);
  std::vector<double> d(spec.vary.size());
  for (std::size_t i = 0; i < spec.vary.size(); ++i) d[i] = draw(spec.vary[i], spec.seed, sample, i, cell);
  return d;
}

/// The scenario with parameters `set` (index, drawn number) applied to its YAML; values
/// (sized as spec.vary) receives the value written at each path.
Scenario apply_draws(const SweepSpec& spec, const Prepared& prep,
                     const std::vector<std::pair<std::size_t, double>>& set, std::vector<double>* values) {
  if (set.empty()) return prep.base;
  YAML::Node root;
  {
    const std::lock_guard<std::mutex> g(*prep.lock);
    root = YAML::Clone(prep.root);
  }
  for (const auto& [i, d] : set) {
    const SweepParameter& p = spec.vary[i];
    const std::vector<std::string> keys = split(p.path, '.');
    YAML::Node value;
    double used = d;
    if (p.relative) {
      std::vector<double> b;
      const YAML::Node at = find_path(root, keys);
      if (at.IsDefined() && !at.IsNull()) {
        if (!yaml_numbers(at, b))
          throw std::invalid_argument("sweep parameter " + p.path + ": the scenario's value there is not a number "
                                      "(a relative parameter scales a number or a list of numbers)");
      } else {
        if (!effective_value(prep.base, p.path, b))
          throw std::invalid_argument("sweep parameter " + p.path +
                                      ": absent from the scenario, and no effective value is known for it: a relative "
                                      "parameter needs one (set the key in the scenario, or vary it with an absolute "
                                      "distribution; docs/sweep.md)");
      }
      if (b.size() == 1) {
        used = d * b[0];
        value = YAML::Node(number_text(used));
      } else {
        value = YAML::Node(YAML::NodeType::Sequence);
        for (const double x : b) value.push_back(number_text(d * x));
        value.SetStyle(YAML::EmitterStyle::Flow);
        used = d * b[0];
      }
    } else {
      value = YAML::Node(number_text(d));
    }
    set_path(root, p.path, keys, value);
    if (values) (*values)[i] = used;
  }
  return detail::parse_scenario_tree(root, prep.src.base_dir, prep.src.origin);
}

/// The impact count of spec.impacts (0: the scenario's), stretching a pattern or a
/// previous-impact schedule that has fewer.
void apply_impacts(Scenario& s, int impacts) {
  try {
    set_impacts(s, impacts);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("SweepSpec.") + e.what());
  }
}

int scheduled_impacts(const Scenario& s) {
  const int n = s.loop.schedule.impacts();
  return s.options.max_impacts > 0 ? std::min(n, s.options.max_impacts) : n;
}

double to_mm(double m) { return 1e3 * m; }

/// The one place a run becomes a row (add a column here, in SweepRow and in record()).
void fill_row(SweepRow& row, const SimResult& r, const Scenario& s) {
  const ErrorWindows& w = r.error_windows;
  row.status = to_string(r.status);
  row.message = r.message;
  row.impacts = r.impact_count;
  row.drops = r.drops;
  row.drop_reason = to_string(r.drop);
  row.mean_error_mm = to_mm(w.mean());
  row.p50_error_mm = to_mm(w.quantile(0.5));
  row.p95_error_mm = to_mm(w.quantile(0.95));
  row.max_error_mm = to_mm(w.max());
  row.worst_window_p95_mm = w.windows() > 0 || w.dropped_windows() > 0 ? to_mm(w.worst().p95) : 0.0;
  row.non_finite_errors = w.non_finite();
  row.envelope_exits = r.counts.total();
  row.sim_time_s = r.sim_time;
  // online identification (docs/identification.md): the estimates against the sample's truth
  row.identifying = r.identifying ? 1 : 0;
  row.model_updates = r.model_updates;
  if (r.identifying) {
    const estimation::ModelEstimate& e = r.identification;
    const double e_true = 0.5 * (s.world.rebound[0].restitution + s.world.rebound[1].restitution);
    row.kd_identified = e.drag.identified ? 1 : 0;
    row.e_identified = e.restitution.identified ? 1 : 0;
    row.kd_error_pct = 100.0 * (e.drag.value / s.world.ball.kd() - 1.0);
    row.e_error_pct = 100.0 * (e.restitution.value / e_true - 1.0);
  }
}

struct Field {
  std::string name, text;
  bool is_text = false;
};

/// The row as named fields, in column order: the one list the CSV, sweep_columns and
/// sweep_fields come from.
std::vector<Field> record(const SweepRow& r, const std::vector<SweepParameter>* vary) {
  std::vector<Field> f;
  const auto num = [&](const std::string& name, double v) { f.push_back({name, number_text(v), false}); };
  const auto integer = [&](const std::string& name, long long v) { f.push_back({name, std::to_string(v), false}); };
  const auto text = [&](const std::string& name, const std::string& v) { f.push_back({name, v, true}); };
  integer("sample", r.sample);
  f.push_back({"sensor_seed", std::to_string(r.sensor_seed), false});
  for (std::size_t i = 0; i < r.values.size(); ++i) {
    const std::string path = vary && i < vary->size() ? (*vary)[i].path : "parameter" + std::to_string(i);
    num(path, r.values[i]);
    num(path + "_draw", i < r.draws.size() ? r.draws[i] : kNaN);
  }
  text("status", r.status);
  integer("impacts", r.impacts);
  integer("scheduled_impacts", r.scheduled_impacts);
  integer("drops", r.drops);
  text("drop_reason", r.drop_reason);
  num("mean_error_mm", r.mean_error_mm);
  num("p50_error_mm", r.p50_error_mm);
  num("p95_error_mm", r.p95_error_mm);
  num("max_error_mm", r.max_error_mm);
  num("worst_window_p95_mm", r.worst_window_p95_mm);
  integer("non_finite_errors", r.non_finite_errors);
  integer("envelope_exits", r.envelope_exits);
  num("sim_time_s", r.sim_time_s);
  integer("identifying", r.identifying);
  integer("kd_identified", r.kd_identified);
  integer("e_identified", r.e_identified);
  num("kd_error_pct", r.kd_error_pct);
  num("e_error_pct", r.e_error_pct);
  integer("model_updates", r.model_updates);
  num("wall_s", r.wall_s);
  text("message", r.message);
  return f;
}

std::string csv_quote(const std::string& s) { return viz::csv_field(s, viz::CsvQuote::kAlways); }  // RFC 4180

bool failed_setup(const SweepRow& r) { return r.status == "setup_error" || r.status == "run_error"; }

}  // namespace

// ---- parameters ------------------------------------------------------------------------
void SweepParameter::validate() const {
  check_path(path);
  const std::string who = "sweep parameter " + path + " (" + kind_name(*this) + "): ";
  switch (kind) {
    case kUniform:
      if (!std::isfinite(lo) || !std::isfinite(hi))
        throw std::invalid_argument(who + "lo = " + number_text(lo) + ", hi = " + number_text(hi) + ": expected finite numbers");
      if (!(lo < hi))
        throw std::invalid_argument(who + "lo = " + number_text(lo) + " >= hi = " + number_text(hi) + ": expected lo < hi");
      break;
    case kNormal:
      if (!std::isfinite(mean)) throw std::invalid_argument(who + "mean = " + number_text(mean) + ": expected a finite number");
      if (!std::isfinite(sd) || sd < 0.0)
        throw std::invalid_argument(who + "sd = " + number_text(sd) + ": expected a finite number >= 0");
      break;
    case kGrid:
      if (values.empty()) throw std::invalid_argument(who + "values: empty, expected at least one value");
      for (const double v : values)
        if (!std::isfinite(v)) throw std::invalid_argument(who + "values: " + number_text(v) + " is not a finite number");
      break;
    default:
      throw std::invalid_argument(who + "kind = " + std::to_string(static_cast<int>(kind)) + ": expected uniform, normal or grid");
  }
}

SweepParameter parse_sweep_parameter(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument("sweep parameter '" + text +
                                "': expected PATH=SPEC, e.g. world.rebound.restitution=uniform:0.68:0.92");
  SweepParameter p;
  p.path = text.substr(0, eq);
  check_path(p.path);
  const std::string spec = text.substr(eq + 1);
  const std::size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string args = colon == std::string::npos ? "" : spec.substr(colon + 1);
  const std::string who = "sweep parameter " + p.path + "=" + spec + ": ";
  const auto numbers = [&](char sep, std::size_t want) {
    std::vector<double> out;
    if (colon == std::string::npos || args.empty()) throw std::invalid_argument(who + "no numbers after '" + kind + ":'");
    for (const std::string& s : split(args, sep)) {
      double v = 0.0;
      if (!parse_number(s, v)) throw std::invalid_argument(who + "'" + s + "' is not a finite number");
      out.push_back(v);
    }
    if (want > 0 && out.size() != want)
      throw std::invalid_argument(who + "expected " + std::to_string(want) + " numbers after '" + kind + ":', got " +
                                  std::to_string(out.size()));
    return out;
  };
  if (kind == "uniform" || kind == "scale") {
    const std::vector<double> v = numbers(':', 2);
    p.kind = SweepParameter::kUniform;
    p.lo = v[0];
    p.hi = v[1];
  } else if (kind == "normal" || kind == "scale_normal") {
    const std::vector<double> v = numbers(':', 2);
    p.kind = SweepParameter::kNormal;
    p.mean = v[0];
    p.sd = v[1];
  } else if (kind == "grid" || kind == "scale_grid") {
    p.kind = SweepParameter::kGrid;
    p.values = numbers(',', 0);
  } else {
    throw std::invalid_argument(who + "unknown kind '" + kind +
                                "' (expected uniform:LO:HI, normal:MEAN:SD, grid:V1,V2,..., scale:LO:HI, "
                                "scale_normal:MEAN:SD or scale_grid:F1,F2,...)");
  }
  p.relative = kind.rfind("scale", 0) == 0;
  p.validate();
  return p;
}

std::string to_string(const SweepParameter& p) {
  std::string s = p.path + "=" + kind_name(p) + ":";
  switch (p.kind) {
    case SweepParameter::kUniform: return s + number_text(p.lo) + ":" + number_text(p.hi);
    case SweepParameter::kNormal: return s + number_text(p.mean) + ":" + number_text(p.sd);
    case SweepParameter::kGrid:
      for (std::size_t i = 0; i < p.values.size(); ++i) s += (i ? "," : "") + number_text(p.values[i]);
      return s;
  }
  return s;
}

// ---- spec ------------------------------------------------------------------------------
namespace {
/// SweepSpec::validate against the scenario read once.
void validate_with(const SweepSpec& spec, const Prepared& prep);
}  // namespace

void SweepSpec::validate() const { validate_with(*this, prepare(*this)); }

namespace {
void validate_with(const SweepSpec& spec, const Prepared& prep) {
  const int samples = spec.samples, impacts = spec.impacts, survive = spec.survive;
  const std::vector<SweepParameter>& vary = spec.vary;
  if (samples < 1 || samples > kMaxSweepSamples)
    throw std::invalid_argument("SweepSpec.samples = " + std::to_string(samples) + ": expected a count in [1, " +
                                std::to_string(kMaxSweepSamples) + "] (docs/sweep.md, Limits)");
  if (impacts < 0 || impacts > kMaxImpacts)
    throw std::invalid_argument("SweepSpec.impacts = " + std::to_string(impacts) +
                                ": expected 0 (the scenario's) or a count in [1, 1e6] (docs/sweep.md, Limits)");
  if (survive < 0 || survive > kMaxImpacts)
    throw std::invalid_argument("SweepSpec.survive = " + std::to_string(survive) +
                                ": expected 0 (every impact) or a count in [1, 1e6]");
  if (impacts > 0 && survive > impacts)
    throw std::invalid_argument("SweepSpec.survive = " + std::to_string(survive) + ": more than impacts = " +
                                std::to_string(impacts));
  std::uint64_t cells = 1;
  for (std::size_t i = 0; i < vary.size(); ++i) {
    const std::string who = "SweepSpec.vary[" + std::to_string(i) + "] ";
    try {
      vary[i].validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(who + e.what());
    }
    if (vary[i].path == "sensor.seed")
      throw std::invalid_argument(who + "sensor.seed: reserved (the sweep sets each sample's noise seed from its seed)");
    if (vary[i].path == "output") throw std::invalid_argument(who + "output: reserved (a sweep writes no files per sample)");
    for (std::size_t j = 0; j < i; ++j) {
      const std::string& a = vary[j].path;
      const std::string& b = vary[i].path;
      if (a == b) throw std::invalid_argument(who + b + ": the same path as vary[" + std::to_string(j) + "]");
      if (b.compare(0, a.size() + 1, a + ".") == 0 || a.compare(0, b.size() + 1, b + ".") == 0)
        throw std::invalid_argument(who + b + ": overlaps vary[" + std::to_string(j) + "] " + a);
    }
    if (vary[i].kind == SweepParameter::kGrid) {
      cells *= vary[i].values.size();
      if (cells > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument(who + vary[i].path + ": the grids' full factorial has more than 2^31 cells");
    }
  }
  // The scenario parsed (prepare), and each parameter's path takes its bounds.
  Scenario base = prep.base;
  apply_impacts(base, impacts);  // throws naming SweepSpec.impacts
  for (std::size_t i = 0; i < vary.size(); ++i) {
    const SweepParameter& p = vary[i];
    std::vector<double> trial;
    if (p.kind == SweepParameter::kUniform) trial = {p.lo, p.hi};
    else if (p.kind == SweepParameter::kNormal) trial = {p.mean};
    else trial = p.values;
    for (const double d : trial) {
      try {
        apply_draws(spec, prep, {{i, d}}, nullptr);
      } catch (const std::exception& e) {
        throw std::invalid_argument("SweepSpec.vary[" + std::to_string(i) + "] " + p.path + " = " + number_text(d) +
                                    (p.relative ? " (a factor)" : "") + ": " + e.what());
      }
    }
  }
}
}  // namespace

// ---- columns ---------------------------------------------------------------------------
std::vector<std::string> sweep_columns(const SweepSpec& spec) {
  SweepRow r;
  r.values.assign(spec.vary.size(), 0.0);
  r.draws.assign(spec.vary.size(), 0.0);
  std::vector<std::string> names;
  for (const Field& f : record(r, &spec.vary)) names.push_back(f.name);
  return names;
}

std::vector<std::string> sweep_fields(const SweepRow& row) {
  std::vector<std::string> out;
  for (const Field& f : record(row, nullptr)) out.push_back(f.text);
  return out;
}

// ---- samples ---------------------------------------------------------------------------
namespace {
Scenario sample_scenario(const SweepSpec& spec, const Prepared& prep, int sample, std::vector<double>* values,
                         std::vector<double>* draws, std::uint64_t* sensor_seed) {
  if (sample < 0) throw std::invalid_argument("sweep sample = " + std::to_string(sample) + ": expected an index >= 0");
  for (const SweepParameter& p : spec.vary) p.validate();  // (an empty grid would divide by zero below)
  const std::vector<double> d = draws_of(spec, sample);
  const std::uint64_t seed = counter_hash(spec.seed, static_cast<std::uint64_t>(sample), kSensorStream);
  if (draws) *draws = d;
  if (sensor_seed) *sensor_seed = seed;
  std::vector<double> v(spec.vary.size(), kNaN);
  std::vector<std::pair<std::size_t, double>> set;
  for (std::size_t i = 0; i < d.size(); ++i) set.emplace_back(i, d[i]);
  Scenario s = apply_draws(spec, prep, set, &v);
  if (values) *values = v;
  s.sensor.seed = seed;
  s.camera.camera.seed = seed;
  s.output_dir.clear();
  if (spec.kinematic) s.mode = PaddleMode::kKinematic;
  apply_impacts(s, spec.impacts);
  s.validate();
  return s;
}

/// One sample's row; prep null: the scenario is read for this sample alone.
SweepRow sample_row(const SweepSpec& spec, const Prepared* prep, int sample) {
  const auto t0 = std::chrono::steady_clock::now();
  SweepRow row;
  row.sample = sample;
  row.values.assign(spec.vary.size(), kNaN);
  bool running = false;
  try {
    Scenario s = prep ? sample_scenario(spec, *prep, sample, &row.values, &row.draws, &row.sensor_seed)
                      : sweep_sample_scenario(spec, sample, &row.values, &row.draws, &row.sensor_seed);
    row.scheduled_impacts = scheduled_impacts(s);
    Simulator simulator = make_simulator(s);
    running = true;
    fill_row(row, simulator.run(s.initial), s);
  } catch (const std::exception& e) {
    row.status = running ? "run_error" : "setup_error";
    row.message = e.what();
  } catch (...) {
    row.status = running ? "run_error" : "setup_error";
    row.message = "unknown exception";
  }
  if (row.draws.size() != spec.vary.size()) row.draws.assign(spec.vary.size(), kNaN);
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return row;
}
}  // namespace

Scenario sweep_sample_scenario(const SweepSpec& spec, int sample, std::vector<double>* values, std::vector<double>* draws,
                               std::uint64_t* sensor_seed) {
  return sample_scenario(spec, prepare(spec), sample, values, draws, sensor_seed);
}

SweepRow run_sweep_sample(const SweepSpec& spec, int sample) { return sample_row(spec, nullptr, sample); }

std::vector<SweepRow> run_sweep_samples(const SweepSpec& spec, const std::vector<int>& samples) {
  std::vector<SweepRow> rows;
  rows.reserve(samples.size());
  std::unique_ptr<Prepared> prep;
  try {
    prep = std::make_unique<Prepared>(prepare(spec));
  } catch (const std::exception&) {  // every row is a setup error with the message: as one by one
    for (const int k : samples) rows.push_back(sample_row(spec, nullptr, k));
    return rows;
  }
  for (const int k : samples) rows.push_back(sample_row(spec, prep.get(), k));
  return rows;
}

std::vector<SweepRow> run_sweep(const SweepSpec& spec, int threads, const SweepProgress& progress) {
  if (threads > kMaxSweepThreads)
    throw std::invalid_argument("run_sweep threads = " + std::to_string(threads) + ": expected <= 0 (all cores) or a count in [1, " +
                                std::to_string(kMaxSweepThreads) + "] (docs/sweep.md, Limits)");
  const Prepared prep = prepare(spec);  // the scenario is read once (docs/sweep.md)
  validate_with(spec, prep);
  int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  n = std::max(1, std::min({n, spec.samples, kMaxSweepThreads}));
  std::vector<SweepRow> rows(static_cast<std::size_t>(spec.samples));
  std::atomic<int> next{0};
  std::mutex lock;
  int done = 0;
  std::exception_ptr error;  // the first exception of a worker or of `progress`: stops the sweep
  const auto work = [&]() noexcept {
    for (;;) {
      const int k = next.fetch_add(1);
      if (k >= spec.samples) return;
      try {
        rows[static_cast<std::size_t>(k)] = sample_row(spec, &prep, k);
        if (progress) {
          const std::lock_guard<std::mutex> g(lock);
          ++done;
          if (!error) progress(rows[static_cast<std::size_t>(k)], done);
        }
      } catch (...) {  // rethrown below, after every started thread joined
        const std::lock_guard<std::mutex> g(lock);
        if (!error) error = std::current_exception();
        next.store(spec.samples);
      }
    }
  };
  if (n == 1) {
    work();
  } else {
    // Threads that cannot be started are an error, not an abort: the sweep stops, the
    // pool joins the threads it started, then throws.
    std::vector<std::thread> pool;
    std::string start_error;
    try {
      pool.reserve(static_cast<std::size_t>(n));
      for (int t = 0; t < n; ++t) pool.emplace_back(work);
    } catch (const std::exception& e) {
      start_error = "run_sweep: cannot start thread " + std::to_string(pool.size() + 1) + " of " + std::to_string(n) +
                    " (" + e.what() + "): give fewer threads";
      next.store(spec.samples);
    }
    for (std::thread& t : pool) t.join();
    if (!start_error.empty()) throw std::runtime_error(start_error);
  }
  if (error) std::rethrow_exception(error);
  return rows;
}

// ---- summary ---------------------------------------------------------------------------
std::vector<double> survival_curve(const std::vector<SweepRow>& rows, int impacts) {
  if (rows.empty()) return {};
  std::vector<int> at_least(static_cast<std::size_t>(std::max(0, impacts)) + 1, 0);
  for (const SweepRow& r : rows)
    for (int n = 0; n <= std::min(r.impacts, impacts); ++n) ++at_least[static_cast<std::size_t>(n)];
  std::vector<double> s(at_least.size());
  for (std::size_t n = 0; n < s.size(); ++n) s[n] = static_cast<double>(at_least[n]) / static_cast<double>(rows.size());
  return s;
}

SweepSummary summarize_sweep(const SweepSpec& spec, const std::vector<SweepRow>& rows, int bins) {
  if (bins < 1) throw std::invalid_argument("summarize_sweep bins = " + std::to_string(bins) + ": expected >= 1");
  SweepSummary sum;
  sum.samples = static_cast<int>(rows.size());
  for (const SweepRow& r : rows) {
    sum.max_impacts = std::max(sum.max_impacts, r.scheduled_impacts);
    sum.setup_errors += failed_setup(r) ? 1 : 0;
  }
  sum.survive = spec.survive > 0 ? spec.survive : sum.max_impacts;
  const auto survived = [&](const SweepRow& r) { return !failed_setup(r) && r.impacts >= sum.survive; };
  for (const SweepRow& r : rows) sum.survived += survived(r) ? 1 : 0;
  sum.survival = survival_curve(rows, sum.max_impacts);
  const auto median_p95 = [](std::vector<double> p95) {
    if (p95.empty()) return kNaN;
    std::sort(p95.begin(), p95.end());
    return ErrorWindows::sorted_quantile(p95.data(), p95.size(), 0.5);
  };
  {
    std::vector<double> p95;
    for (const SweepRow& r : rows)
      if (r.impacts > 0 && std::isfinite(r.p95_error_mm)) p95.push_back(r.p95_error_mm);
    sum.p95_median_mm = median_p95(p95);
  }
  for (std::size_t i = 0; i < spec.vary.size(); ++i) {
    SweepParameterSummary ps;
    ps.path = spec.vary[i].path;
    // (value, survived, p95 or NaN) of the rows with a finite value.
    struct Point {
      double v;
      bool ok;
      double p95;
    };
    std::vector<Point> pts;
    for (const SweepRow& r : rows)
      if (i < r.values.size() && std::isfinite(r.values[i]))
        pts.push_back({r.values[i], survived(r), r.impacts > 0 ? r.p95_error_mm : kNaN});
    std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.v < b.v; });
    if (pts.empty()) {
      sum.parameters.push_back(ps);
      continue;
    }
    ps.min = pts.front().v;
    ps.max = pts.back().v;
    // Bins: one per distinct value of a grid, else `bins` equal widths over [min, max].
    if (spec.vary[i].kind == SweepParameter::kGrid) {
      for (const Point& p : pts)
        if (ps.bins.empty() || ps.bins.back().lo != p.v) ps.bins.push_back({p.v, p.v});
    } else {
      const int nb = ps.max > ps.min ? bins : 1;
      for (int b = 0; b < nb; ++b)
        ps.bins.push_back({ps.min + (ps.max - ps.min) * b / nb, b + 1 == nb ? ps.max : ps.min + (ps.max - ps.min) * (b + 1) / nb});
    }
    std::vector<std::vector<double>> p95s(ps.bins.size());
    for (const Point& p : pts) {
      std::size_t b = 0;
      if (spec.vary[i].kind == SweepParameter::kGrid) {
        while (ps.bins[b].lo != p.v) ++b;
      } else if (ps.max > ps.min) {
        b = std::min(ps.bins.size() - 1,
                     static_cast<std::size_t>(std::floor((p.v - ps.min) / (ps.max - ps.min) * static_cast<double>(ps.bins.size()))));
      }
      ++ps.bins[b].count;
      ps.bins[b].survived += p.ok ? 1 : 0;
      if (std::isfinite(p.p95)) p95s[b].push_back(p.p95);
    }
    for (std::size_t b = 0; b < ps.bins.size(); ++b) {
      SweepBin& bin = ps.bins[b];
      bin.survival = bin.count > 0 ? static_cast<double>(bin.survived) / bin.count : 0.0;
      bin.p95_median_mm = median_p95(p95s[b]);
      bin.p95_max_mm = p95s[b].empty() ? kNaN : *std::max_element(p95s[b].begin(), p95s[b].end());
    }
    // The envelope: the longest run of surviving samples in the order of this value, the
    // samples of one value taken together (a value shared with a failure is out).
    struct Group {
      double v;
      int count;
      bool ok;
    };
    std::vector<Group> groups;
    for (const Point& p : pts) {
      if (!groups.empty() && groups.back().v == p.v) {
        ++groups.back().count;
        groups.back().ok = groups.back().ok && p.ok;
      } else {
        groups.push_back({p.v, 1, p.ok});
      }
    }
    ps.envelope_is_full = true;
    for (const Group& g : groups) ps.envelope_is_full = ps.envelope_is_full && g.ok;
    for (std::size_t a = 0; a < groups.size();) {
      if (!groups[a].ok) {
        ++a;
        continue;
      }
      std::size_t b = a;
      int count = 0;
      while (b < groups.size() && groups[b].ok) count += groups[b++].count;
      const double lo = groups[a].v, hi = groups[b - 1].v;
      if (!ps.envelope_found || count > ps.envelope_samples ||
          (count == ps.envelope_samples && hi - lo > ps.envelope_hi - ps.envelope_lo)) {
        ps.envelope_found = true;
        ps.envelope_samples = count;
        ps.envelope_lo = lo;
        ps.envelope_hi = hi;
      }
      a = b;
    }
    sum.parameters.push_back(ps);
  }
  return sum;
}

std::string envelope_text(const SweepSummary& s) {
  std::ostringstream o;
  o << "survived " << s.survive << " impacts: " << s.survived << "/" << s.samples << " samples";
  if (s.setup_errors > 0) o << " (" << s.setup_errors << " setup or run errors)";
  o << "\n";
  for (const SweepParameterSummary& p : s.parameters) {
    o << "  " << p.path << ": ";
    if (!p.envelope_found) {
      o << "no envelope (no sample survived " << s.survive << " impacts; drawn in [" << short_text(p.min) << ", "
        << short_text(p.max) << "])\n";
      continue;
    }
    o << "every sample with a value in [" << short_text(p.envelope_lo) << ", " << short_text(p.envelope_hi)
      << "] survived " << s.survive << " impacts, whatever the other parameters (" << p.envelope_samples
      << " samples; drawn in [" << short_text(p.min) << ", " << short_text(p.max) << "]"
      << (p.envelope_is_full ? ": the whole range" : "") << ")\n";
  }
  return o.str();
}

// ---- files -----------------------------------------------------------------------------
void write_sweep_csv(std::ostream& out, const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  const std::vector<std::string> cols = sweep_columns(spec);
  for (std::size_t c = 0; c < cols.size(); ++c) out << (c ? "," : "") << cols[c];
  out << "\n";
  for (const SweepRow& r : rows) {
    const std::vector<Field> f = record(r, &spec.vary);
    if (f.size() != cols.size())
      throw std::invalid_argument("write_sweep_csv: row " + std::to_string(r.sample) + " has " +
                                  std::to_string(r.values.size()) + " parameter values, the spec " +
                                  std::to_string(spec.vary.size()));
    for (std::size_t c = 0; c < f.size(); ++c) out << (c ? "," : "") << (f[c].is_text ? csv_quote(f[c].text) : f[c].text);
    out << "\n";
  }
}

void write_survival_csv(std::ostream& out, const SweepSummary& s) {
  out << "impacts,survival\n";
  for (std::size_t n = 0; n < s.survival.size(); ++n) out << n << "," << number_text(s.survival[n]) << "\n";
}

void write_bins_csv(std::ostream& out, const SweepParameterSummary& p) {
  out << "lo,hi,count,survived,survival,p95_median_mm,p95_max_mm\n";
  for (const SweepBin& b : p.bins)
    out << number_text(b.lo) << "," << number_text(b.hi) << "," << b.count << "," << b.survived << ","
        << number_text(b.survival) << "," << number_text(b.p95_median_mm) << "," << number_text(b.p95_max_mm) << "\n";
}

}  // namespace juggler::sim
