// The report queue (see include/juggler/runtime/ball_source.h).
#include "juggler/runtime/ball_source.h"

#include <cmath>

namespace juggler::runtime {

void ReportQueue::reset(double, const ball::BallState&) {
  count_ = 0;
  overflows_ = refused_ = 0;
}

bool ReportQueue::push(const BallReport& r) {
  if (!std::isfinite(r.t_deliver) || !std::isfinite(r.t_state) || !r.state.is_finite()) {
    ++refused_;
    return false;
  }
  if (count_ == pending_.size()) {
    ++overflows_;
    return false;
  }
  pending_[count_++] = r;
  return true;
}

bool ReportQueue::poll(double t_now, BallReport& out) {
  if (count_ == 0) return false;
  std::size_t best = 0;  // the first of the earliest deliveries
  for (std::size_t i = 1; i < count_; ++i)
    if (pending_[i].t_deliver < pending_[best].t_deliver) best = i;
  if (pending_[best].t_deliver > t_now) return false;
  out = pending_[best];
  for (std::size_t i = best + 1; i < count_; ++i) pending_[i - 1] = pending_[i];
  --count_;
  return true;
}

}  // namespace juggler::runtime
