// Streaming error statistics (see include/juggler/sim/error_windows.h). Written by hand:
// a window's exact order statistics need only std::nth_element on a preallocated copy,
// and the whole-run quantiles a fixed log histogram (no Debian library offers a bounded,
// allocation-free streaming quantile with a stated accuracy that is worth a dependency).
#include "juggler/sim/error_windows.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "juggler/core/validate.h"

namespace juggler::sim {

ErrorWindows::ErrorWindows(int window, int max_windows) : window_(window) {
  const Validator v("ErrorWindows");
  v.require(window >= 1, "window", window, "an integer >= 1 (impacts per window)");
  v.require(max_windows >= 1, "max_windows", max_windows, "an integer >= 1 (windows kept)");
  current_.assign(static_cast<std::size_t>(window), 0.0);
  scratch_.assign(static_cast<std::size_t>(window), 0.0);
  ring_.assign(static_cast<std::size_t>(max_windows), ErrorWindow());
}

void ErrorWindows::clear() noexcept {
  filled_ = 0;
  head_ = kept_ = completed_ = 0;
  worst_ = ErrorWindow();
  histogram_.fill(0);
  count_ = non_finite_ = 0;
  sum_ = max_ = min_ = 0.0;
}

int ErrorWindows::bin_of(double e) noexcept {
  if (!(e >= kHistogramLow)) return 0;  // below the range (and 0)
  if (e >= kHistogramHigh) return kBins;
  const int b = static_cast<int>(std::floor(std::log10(e / kHistogramLow) * kBinsPerDecade));
  return std::clamp(b, 0, kBins - 1);
}

double ErrorWindows::sorted_quantile(const double* x, std::size_t n, double q) noexcept {
  if (n == 0) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const double h = q * static_cast<double>(n - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= n) return x[n - 1];
  return x[lo] + (h - static_cast<double>(lo)) * (x[lo + 1] - x[lo]);
}

ErrorWindow ErrorWindows::summarize(long first, int n) const noexcept {
  ErrorWindow w;
  w.first = first;
  w.count = n;
  if (n == 0) return w;
  double* s = scratch_.data();
  std::copy(current_.begin(), current_.begin() + n, s);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += s[i];
  w.mean = sum / n;
  // The type-7 quantile at q needs the order statistics floor(h) and floor(h) + 1,
  // h = q (n - 1): partial selections, each on the part not yet ordered.
  auto at = [&](double q) {
    const double h = q * (n - 1);
    const int lo = static_cast<int>(std::floor(h));
    std::nth_element(s, s + lo, s + n);
    const double a = s[lo];
    if (lo + 1 >= n) return a;
    const double b = *std::min_element(s + lo + 1, s + n);
    return a + (h - lo) * (b - a);
  };
  w.max = *std::max_element(s, s + n);
  w.p95 = at(0.95);
  w.p50 = at(0.5);
  return w;
}

void ErrorWindows::add(double e) noexcept {
  if (!std::isfinite(e)) {
    ++non_finite_;
    return;
  }
  if (count_ == 0) min_ = max_ = e;
  ++count_;
  sum_ += e;
  max_ = std::max(max_, e);
  min_ = std::min(min_, e);
  ++histogram_[static_cast<std::size_t>(bin_of(e))];
  current_[static_cast<std::size_t>(filled_++)] = e;
  if (filled_ < window_) return;
  const ErrorWindow w = summarize(count_ - window_ + 1, window_);
  filled_ = 0;
  ++completed_;
  if (worst_.count == 0 || w.p95 > worst_.p95) worst_ = w;
  const long cap = static_cast<long>(ring_.size());
  ring_[static_cast<std::size_t>((head_ + kept_) % cap)] = w;
  if (kept_ < cap) ++kept_;
  else head_ = (head_ + 1) % cap;
}

const ErrorWindow& ErrorWindows::window(std::size_t i) const {
  if (i >= static_cast<std::size_t>(kept_))
    throw std::out_of_range("ErrorWindows::window(" + std::to_string(i) + "): " + std::to_string(kept_) +
                            " windows kept");
  return ring_.at(static_cast<std::size_t>((head_ + static_cast<long>(i)) % static_cast<long>(ring_.size())));
}

ErrorWindow ErrorWindows::partial() const noexcept { return summarize(count_ - filled_ + 1, filled_); }

double ErrorWindows::quantile(double q) const noexcept {
  if (count_ == 0) return 0.0;
  q = std::isnan(q) ? 0.5 : std::clamp(q, 0.0, 1.0);
  const long k = std::lround(q * static_cast<double>(count_ - 1));  // 0-based order statistic
  long seen = 0;
  int b = 0;
  for (; b <= kBins; ++b) {
    seen += histogram_[static_cast<std::size_t>(b)];
    if (seen > k) break;
  }
  double v;
  if (b >= kBins) v = max_;
  else v = kHistogramLow * std::pow(10.0, (b + 0.5) / kBinsPerDecade);  // the bin's geometric middle
  return std::clamp(v, min_, max_);
}

}  // namespace juggler::sim
