// Recorders of simulated runs (see include/juggler/sim/recorder.h).
#include "juggler/sim/recorder.h"

#include <filesystem>
#include <stdexcept>

#include <juggler/viz/output_dir.h>
#include <juggler/viz/text.h>

namespace juggler::sim {

namespace {
const char* side(int k) { return k == 0 ? "right" : k == 1 ? "left" : "none"; }

/// Trace values: 10 significant digits (0.1 nm at 1 m), the files' fixed width.
void put(std::string& b, double x) {
  b.push_back(',');
  viz::append_scientific(b, x, 9);
}
void put_vec(std::string& b, const Vec3& v) {
  for (int c = 0; c < 3; ++c) put(b, v[c]);
}

std::unique_ptr<viz::AtomicFile> open_out(const std::string& path) { return std::make_unique<viz::AtomicFile>(path); }
}  // namespace

bool is_plain_name(const std::string& name) {
  if (name.empty() || name.size() > 200 || name[0] == '.') return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

// ---- memory --------------------------------------------------------------------------
void MemoryRecorder::begin(const RunInfo& info) {
  info_ = info;
  rows_.clear();
  impacts_.clear();
  stride_ = 1;
  offered_ = 0;
}

void MemoryRecorder::row(const TraceRow& row) {
  if (offered_++ % stride_ != 0) return;
  if (rows_.size() >= max_rows_) {  // thin: keep every other row, double the stride
    std::size_t w = 0;
    for (std::size_t r = 0; r < rows_.size(); r += 2) rows_[w++] = std::move(rows_[r]);
    rows_.resize(w);
    stride_ *= 2;
    if ((offered_ - 1) % stride_ != 0) return;
  }
  rows_.push_back(row);
}

void MemoryRecorder::impact(const ImpactOutcome& o) { impacts_.push_back(o); }

// ---- CSV -----------------------------------------------------------------------------
OutputFiles output_files(const std::string& dir, const std::string& name) {
  const std::filesystem::path d(dir);
  OutputFiles f;
  f.ball = (d / (name + "_ball.csv")).string();
  f.paddles = (d / (name + "_paddles.csv")).string();
  f.joints = (d / (name + "_joints.csv")).string();
  f.impacts = (d / (name + "_impacts.csv")).string();
  f.summary = (d / (name + "_summary.txt")).string();
  return f;
}

CsvRecorder::CsvRecorder(const std::string& dir, const std::string& name) {
  if (!is_plain_name(name))
    throw std::invalid_argument("CsvRecorder: the run name '" + name +
                                "' is not a plain file name (letters, digits, '_', '-', '.', not starting with '.')");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the output folder " + dir + ": " + ec.message());
  files_ = output_files(dir, name);
}

CsvRecorder::~CsvRecorder() = default;  // files not committed: their temporary names removed

void CsvRecorder::begin(const RunInfo& info) {
  for (auto* f : {&ball_, &paddles_, &joints_, &impacts_}) f->reset();
  ball_ = open_out(files_.ball);
  paddles_ = open_out(files_.paddles);
  impacts_ = open_out(files_.impacts);
  ball_->file().write("t,x,y,z,vx,vy,vz\n");
  paddles_->file().write(
      "t,right_x,right_y,right_z,right_nx,right_ny,right_nz,left_x,left_y,left_z,left_nx,left_ny,left_nz,"
      "right_ref_x,right_ref_y,right_ref_z,left_ref_x,left_ref_y,left_ref_z\n");
  impacts_->file().write(
      "index,paddle,planned_paddle,planned_time,time,planned_x,planned_y,planned_z,actual_x,actual_y,actual_z,"
      "expected_x,expected_y,expected_z,target_x,target_y,target_z,error_m,plan_error_m,planned_paddle_speed,"
      "paddle_speed,paddle_position_error_m,paddle_orientation_error_rad,paddle_velocity_error,contact_offset_m,"
      "dt_out,next_interval,early_by_time,early_by_distance,replans,"
      // perception (docs/perception.md): the estimate the last plan was made from
      "estimate_time,estimate_position_error_m,estimate_velocity_error,estimate_position_sd_m,"
      "estimate_velocity_sd,estimate_nees,first_estimate_position_error_m,first_estimate_velocity_error,"
      "accel_jump\n");
  if (!info.joint_names.empty()) {
    joints_ = open_out(files_.joints);
    std::string& b = joints_->file().buffer();
    b += "t";
    for (const auto& n : info.joint_names) viz::append_csv_field(b.append(","), n);  // RFC 4180: a name is one field
    b += "\n";
    joints_->file().flush_if_full();
  }
}

void CsvRecorder::row(const TraceRow& r) {
  if (!ball_) return;
  std::string& b = ball_->file().buffer();
  viz::append_number(b, r.t);
  put_vec(b, r.ball_p);
  put_vec(b, r.ball_v);
  b.push_back('\n');
  ball_->file().flush_if_full();
  std::string& p = paddles_->file().buffer();
  viz::append_number(p, r.t);
  put_vec(p, r.paddle_p[0]);
  put_vec(p, r.paddle_n[0]);
  put_vec(p, r.paddle_p[1]);
  put_vec(p, r.paddle_n[1]);
  put_vec(p, r.paddle_ref[0]);
  put_vec(p, r.paddle_ref[1]);
  p.push_back('\n');
  paddles_->file().flush_if_full();
  if (joints_ && r.q.size() > 0) {
    std::string& j = joints_->file().buffer();
    viz::append_number(j, r.t);
    for (int i = 0; i < r.q.size(); ++i) put(j, r.q[i]);
    j.push_back('\n');
    joints_->file().flush_if_full();
  }
}

void CsvRecorder::impact(const ImpactOutcome& i) {
  if (!impacts_) return;
  std::string& b = impacts_->file().buffer();
  b += std::to_string(i.index);
  b += ',';
  b += side(i.paddle);
  b += ',';
  b += side(i.planned_paddle);
  b += ',';
  viz::append_number(b, i.planned_time);
  b += ',';
  viz::append_number(b, i.time);
  for (const Vec3* v : {&i.planned_point, &i.point, &i.expected, &i.target}) put_vec(b, *v);
  for (const double x : {i.error, i.plan_error, i.planned_paddle_speed, i.paddle_speed, i.paddle_position_error,
                         i.paddle_orientation_error, i.paddle_velocity_error, i.contact_offset, i.dt_out,
                         i.next_interval, i.early_by_time, i.early_by_distance})
    put(b, x);
  b += ',';
  b += std::to_string(i.replans);
  for (const double x : {i.estimate_time, i.estimate_position_error, i.estimate_velocity_error, i.estimate_position_sd,
                         i.estimate_velocity_sd, i.estimate_nees, i.first_estimate_position_error,
                         i.first_estimate_velocity_error, i.accel_jump})
    put(b, x);
  b += '\n';
  impacts_->file().flush_if_full();
}

void CsvRecorder::end(const SimResult& r) {
  const bool joints = joints_ != nullptr;
  // The data files first, the summary last: a summary names only complete files.
  for (auto* f : {&ball_, &paddles_, &joints_, &impacts_})
    if (*f) {
      (*f)->commit();
      f->reset();
    }
  const std::string name = std::filesystem::path(files_.summary).filename().string();
  viz::AtomicFile summary(files_.summary);
  summary.file().write(result_line(name.substr(0, name.size() - std::string("_summary.txt").size()), r) +
                       "\nstatus: " + to_string(r.status) + "\nmessage: " + viz::one_line(r.message) + "\n");
  summary.commit();
  std::error_code ec;
  if (!joints) std::filesystem::remove(files_.joints, ec);  // a stale file of an earlier robot run
}

}  // namespace juggler::sim
