#pragma once
// Streaming error statistics of a long run (docs/soak.md): every impact's error
// (docs/model.md section 7) goes in, and what comes out has a bounded size however long
// the run is:
//
//   sim::ErrorWindows w(100);            // windows of 100 impacts (setup: allocates, may throw)
//   for (...) w.add(error);              // noexcept, no allocation
//   w.window(i).p95;                     // window i (oldest kept first): median, p95, max, mean
//   w.quantile(0.95);                    // whole run, from a log histogram (see below)
//
//  - Windows: each run of `window` consecutive impacts gives an ErrorWindow with its exact
//    median, 95th percentile and max (quantiles by linear interpolation between order
//    statistics: numpy's default, "type 7"). The newest `max_windows` are kept (a ring;
//    the default 1000 windows is 100,000 impacts); dropped_windows() counts the older ones,
//    worst() is the window of the largest p95 of the whole run.
//  - Whole run: count, mean and max are exact; quantile(q) is the order statistic
//    x_(round(q (n - 1))) read from a histogram of 100 logarithmic bins per decade over
//    [1e-7, 10] m: within a factor 10^(1/200) (1.16 %) of it for errors in that range
//    (errors below 1e-7 m count as 1e-7 m; the result is clamped to [min, max]).
//  - A non-finite error is counted (non_finite()) and left out of every statistic.
// Memory: about 48 bytes per kept window plus 16 per impact of a window, and 6.4 kB of
// histogram: 56 kB with the defaults. The object is a value (copyable), not thread-safe.
#include <array>
#include <cstddef>
#include <vector>

namespace juggler::sim {

/// The statistics of one window of consecutive impacts (errors in m).
struct ErrorWindow {
  long first = 0;    ///< 1-based index, among the finite errors, of the window's first
  int count = 0;     ///< errors in it (the window size; fewer for partial())
  double p50 = 0.0;  ///< median
  double p95 = 0.0;  ///< 95th percentile
  double max = 0.0;
  double mean = 0.0;
};

class ErrorWindows {
 public:
  static constexpr int kDefaultWindow = 100;
  static constexpr int kDefaultMaxWindows = 1000;
  static constexpr double kHistogramLow = 1e-7;   ///< m
  static constexpr double kHistogramHigh = 10.0;  ///< m
  static constexpr int kBinsPerDecade = 100;

  /// Setup: window >= 1, max_windows >= 1; throws std::invalid_argument
  /// "ErrorWindows.window = 0: expected ..." otherwise.
  explicit ErrorWindows(int window = kDefaultWindow, int max_windows = kDefaultMaxWindows);

  /// One impact's error (m). Never allocates, never throws.
  void add(double error) noexcept;
  /// Forgets everything (the sizes stay).
  void clear() noexcept;

  int window_size() const { return window_; }
  int max_windows() const { return static_cast<int>(ring_.size()); }
  long count() const { return count_; }           ///< finite errors added
  long non_finite() const { return non_finite_; } ///< NaN or infinite errors (left out)
  double mean() const { return count_ > 0 ? sum_ / static_cast<double>(count_) : 0.0; }
  double max() const { return max_; }
  double min() const { return count_ > 0 ? min_ : 0.0; }
  /// Whole-run quantile, q in [0, 1] (clamped; 0 for an empty run): see the file comment.
  double quantile(double q) const noexcept;

  /// Completed windows kept (at most max_windows), window(0) the oldest of them.
  std::size_t windows() const { return static_cast<std::size_t>(kept_); }
  /// Throws std::out_of_range for i >= windows().
  const ErrorWindow& window(std::size_t i) const;
  long completed_windows() const { return completed_; }
  long dropped_windows() const { return completed_ - kept_; }
  /// The completed window of the largest p95 of the whole run (count 0 when none).
  const ErrorWindow& worst() const { return worst_; }
  /// The window in progress (count < window_size(); count 0 when empty). No allocation
  /// (a scratch buffer of the object's own: not safe to call from two threads at once).
  ErrorWindow partial() const noexcept;

  /// The type-7 quantile of sorted values x[0..n-1] (n >= 1), q in [0, 1].
  static double sorted_quantile(const double* x, std::size_t n, double q) noexcept;

 private:
  static constexpr int kBins = 8 * kBinsPerDecade;  // [1e-7, 10) m, then one overflow bin
  ErrorWindow summarize(long first, int n) const noexcept;
  static int bin_of(double e) noexcept;

  int window_;
  std::vector<double> current_;          // the window in progress (window_ slots)
  mutable std::vector<double> scratch_;  // for the order statistics
  int filled_ = 0;
  std::vector<ErrorWindow> ring_;        // kept windows
  long head_ = 0, kept_ = 0, completed_ = 0;
  ErrorWindow worst_;
  std::array<long, kBins + 1> histogram_{};
  long count_ = 0, non_finite_ = 0;
  double sum_ = 0.0, max_ = 0.0, min_ = 0.0;
};

}  // namespace juggler::sim
