#pragma once
// What a run leaves behind: the simulator hands each trace row and each impact to a
// Recorder as the run goes, so that memory does not grow with the length of a run.
//
//  - CsvRecorder streams <dir>/<name>_ball.csv, _paddles.csv, _joints.csv, _impacts.csv
//    and _summary.txt through the output layer (include/juggler/viz/): times and counts
//    in the shortest round-trip form, trace values with 10 significant digits (%.9e),
//    joint names as RFC 4180 fields; two runs of one scenario give byte-identical files.
//    Each file is written under a temporary name ("<file>.tmp-<pid>-<n>", no symlink
//    followed) and renamed into place at end(): a killed run leaves the previous files
//    whole (docs/bad_input.md, "Outputs");
//  - MemoryRecorder keeps the rows in memory, thinned to at most max_rows (when full it
//    drops every other row and doubles its stride: bounded memory, even spacing);
//  - TeeRecorder hands everything to several recorders.
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <juggler/core/types.h>
#include <juggler/sim/result.h>

namespace juggler::viz {
class AtomicFile;
}

namespace juggler::sim {

/// One trace row: the ball, both paddles (actual surface centre and normal, reference
/// centre), the joints (robot runs; empty otherwise).
struct TraceRow {
  double t = 0.0;
  Vec3 ball_p = Vec3::Zero(), ball_v = Vec3::Zero();
  std::array<Vec3, 2> paddle_p{{Vec3::Zero(), Vec3::Zero()}};
  std::array<Vec3, 2> paddle_n{{Vec3::UnitZ(), Vec3::UnitZ()}};
  std::array<Vec3, 2> paddle_ref{{Vec3::Zero(), Vec3::Zero()}};
  Eigen::VectorXd q;
};

/// What a recorder learns at the start of a run.
struct RunInfo {
  std::string name;
  std::string paddles;                   ///< "robot" or "kinematic"
  std::vector<std::string> joint_names;  ///< robot runs
};

class Recorder {
 public:
  virtual ~Recorder() = default;
  virtual void begin(const RunInfo& info) { (void)info; }
  virtual void row(const TraceRow& row) = 0;
  virtual void impact(const ImpactOutcome& outcome) { (void)outcome; }
  virtual void end(const SimResult& result) { (void)result; }
};

class MemoryRecorder final : public Recorder {
 public:
  explicit MemoryRecorder(std::size_t max_rows = 200000) : max_rows_(max_rows < 2 ? 2 : max_rows) {}
  void begin(const RunInfo& info) override;
  void row(const TraceRow& row) override;
  void impact(const ImpactOutcome& outcome) override;
  const RunInfo& info() const { return info_; }
  const std::vector<TraceRow>& rows() const { return rows_; }
  const std::vector<ImpactOutcome>& impacts() const { return impacts_; }
  /// Rows kept: one in `stride()` of those offered.
  long stride() const { return stride_; }

 private:
  std::size_t max_rows_;
  RunInfo info_;
  std::vector<TraceRow> rows_;
  std::vector<ImpactOutcome> impacts_;
  long stride_ = 1, offered_ = 0;
};

/// The files a CsvRecorder writes for run `name` in `dir`.
struct OutputFiles {
  std::string ball, paddles, joints, impacts, summary;
};
OutputFiles output_files(const std::string& dir, const std::string& name);

class CsvRecorder final : public Recorder {
 public:
  /// Creates `dir`; `name` must be a plain file-name stem (letters, digits, '_', '-',
  /// '.', not starting with '.'): the files stay inside `dir`. Throws
  /// std::runtime_error (viz::OutputError) when a file cannot be created,
  /// std::invalid_argument for a bad name. The files get their names at end().
  CsvRecorder(const std::string& dir, const std::string& name);
  ~CsvRecorder() override;
  CsvRecorder(const CsvRecorder&) = delete;
  CsvRecorder& operator=(const CsvRecorder&) = delete;
  void begin(const RunInfo& info) override;
  void row(const TraceRow& row) override;
  void impact(const ImpactOutcome& outcome) override;
  void end(const SimResult& result) override;
  const OutputFiles& files() const { return files_; }

 private:
  OutputFiles files_;
  std::unique_ptr<viz::AtomicFile> ball_, paddles_, joints_, impacts_;
};

class TeeRecorder final : public Recorder {
 public:
  explicit TeeRecorder(std::vector<Recorder*> to) : to_(std::move(to)) {}
  void begin(const RunInfo& info) override {
    for (auto* r : to_) r->begin(info);
  }
  void row(const TraceRow& row) override {
    for (auto* r : to_) r->row(row);
  }
  void impact(const ImpactOutcome& o) override {
    for (auto* r : to_) r->impact(o);
  }
  void end(const SimResult& res) override {
    for (auto* r : to_) r->end(res);
  }

 private:
  std::vector<Recorder*> to_;
};

/// Whether `name` is a plain file-name stem (see CsvRecorder).
bool is_plain_name(const std::string& name);

}  // namespace juggler::sim
