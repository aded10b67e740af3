// Recorders of simulated runs (see include/juggler/sim/recorder.h).
#include "juggler/sim/recorder.h"

#include <filesystem>
#include <stdexcept>

namespace juggler::sim {

namespace {
const char* side(int k) { return k == 0 ? "right" : k == 1 ? "left" : "none"; }

void put_vec(std::FILE* f, const Vec3& v) { std::fprintf(f, ",%.9e,%.9e,%.9e", v.x(), v.y(), v.z()); }

std::FILE* open_out(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  return f;
}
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

CsvRecorder::~CsvRecorder() {
  for (std::FILE* f : {ball_, paddles_, joints_, impacts_})
    if (f) std::fclose(f);
}

void CsvRecorder::begin(const RunInfo& info) {
  for (std::FILE** f : {&ball_, &paddles_, &joints_, &impacts_})
    if (*f) {
      std::fclose(*f);
      *f = nullptr;
    }
  ball_ = open_out(files_.ball);
  paddles_ = open_out(files_.paddles);
  impacts_ = open_out(files_.impacts);
  std::fputs("t,x,y,z,vx,vy,vz\n", ball_);
  std::fputs("t,right_x,right_y,right_z,right_nx,right_ny,right_nz,left_x,left_y,left_z,left_nx,left_ny,left_nz,"
             "right_ref_x,right_ref_y,right_ref_z,left_ref_x,left_ref_y,left_ref_z\n",
             paddles_);
  std::fputs("index,paddle,planned_paddle,planned_time,time,planned_x,planned_y,planned_z,actual_x,actual_y,actual_z,"
             "expected_x,expected_y,expected_z,target_x,target_y,target_z,error_m,plan_error_m,planned_paddle_speed,"
             "paddle_speed,paddle_position_error_m,paddle_orientation_error_rad,paddle_velocity_error,contact_offset_m,"
             "dt_out,next_interval,early_by_time,early_by_distance,replans,"
             // perception (issue 12, docs/perception.md): the estimate the last plan was made from
             "estimate_time,estimate_position_error_m,estimate_velocity_error,estimate_position_sd_m,"
             "estimate_velocity_sd,estimate_nees,first_estimate_position_error_m,first_estimate_velocity_error,"
             "accel_jump\n",
             impacts_);
  if (!info.joint_names.empty()) {
    joints_ = open_out(files_.joints);
    std::fputs("t", joints_);
    for (const auto& n : info.joint_names) std::fprintf(joints_, ",%s", n.c_str());
    std::fputs("\n", joints_);
  } else {
    std::error_code ec;
    std::filesystem::remove(files_.joints, ec);  // a stale file of an earlier robot run
  }
}

void CsvRecorder::row(const TraceRow& r) {
  if (!ball_) return;
  std::fprintf(ball_, "%.17g", r.t);
  put_vec(ball_, r.ball_p);
  put_vec(ball_, r.ball_v);
  std::fputs("\n", ball_);
  std::fprintf(paddles_, "%.17g", r.t);
  put_vec(paddles_, r.paddle_p[0]);
  put_vec(paddles_, r.paddle_n[0]);
  put_vec(paddles_, r.paddle_p[1]);
  put_vec(paddles_, r.paddle_n[1]);
  put_vec(paddles_, r.paddle_ref[0]);
  put_vec(paddles_, r.paddle_ref[1]);
  std::fputs("\n", paddles_);
  if (joints_ && r.q.size() > 0) {
    std::fprintf(joints_, "%.17g", r.t);
    for (int i = 0; i < r.q.size(); ++i) std::fprintf(joints_, ",%.9e", r.q[i]);
    std::fputs("\n", joints_);
  }
}

void CsvRecorder::impact(const ImpactOutcome& i) {
  if (!impacts_) return;
  std::fprintf(impacts_, "%d,%s,%s,%.17g,%.17g", i.index, side(i.paddle), side(i.planned_paddle), i.planned_time,
               i.time);
  for (const Vec3* v : {&i.planned_point, &i.point, &i.expected, &i.target}) put_vec(impacts_, *v);
  for (const double x : {i.error, i.plan_error, i.planned_paddle_speed, i.paddle_speed, i.paddle_position_error,
                         i.paddle_orientation_error, i.paddle_velocity_error, i.contact_offset, i.dt_out,
                         i.next_interval, i.early_by_time, i.early_by_distance})
    std::fprintf(impacts_, ",%.9e", x);
  std::fprintf(impacts_, ",%d", i.replans);
  for (const double x : {i.estimate_time, i.estimate_position_error, i.estimate_velocity_error, i.estimate_position_sd,
                         i.estimate_velocity_sd, i.estimate_nees, i.first_estimate_position_error,
                         i.first_estimate_velocity_error, i.accel_jump})
    std::fprintf(impacts_, ",%.9e", x);
  std::fputs("\n", impacts_);
}

void CsvRecorder::end(const SimResult& r) {
  bool ok = true;
  for (std::FILE** f : {&ball_, &paddles_, &joints_, &impacts_})
    if (*f) {
      ok = std::fclose(*f) == 0 && ok;
      *f = nullptr;
    }
  std::FILE* s = open_out(files_.summary);
  const std::string name = std::filesystem::path(files_.summary).filename().string();
  std::fprintf(s, "%s\nstatus: %s\nmessage: %s\n",
               result_line(name.substr(0, name.size() - std::string("_summary.txt").size()), r).c_str(),
               to_string(r.status), r.message.c_str());
  ok = std::fclose(s) == 0 && ok;
  if (!ok) throw std::runtime_error("writing the CSV files in " + std::filesystem::path(files_.ball).parent_path().string() + " failed");
}

}  // namespace juggler::sim
