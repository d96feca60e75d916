// Latency percentiles over the last N answers (a ring buffer), for the status topic and the admission rule.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <mutex>
#include <vector>

namespace objrec::service {

using Clock = std::chrono::steady_clock;

/// The time from `a` to `b` [ms].
inline double msBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

class LatencyStats {
 public:
  explicit LatencyStats(std::size_t window = 1000) : window_(window) { values_.reserve(window); }

  void add(double ms) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (values_.size() < window_) values_.push_back(ms);
    else values_[next_] = ms;
    next_ = (next_ + 1) % window_;
  }

  struct Percentiles {
    double p50 = 0, p95 = 0, p99 = 0;
  };
  /// Values in the window.
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return values_.size();
  }

  /// The nearest-rank `q` quantile of the window (0 < q <= 1); 0 when empty.
  double quantile(double q) const {
    std::vector<double> v;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      v = values_;
    }
    if (v.empty()) return 0;
    const std::size_t rank = std::min(v.size(), std::size_t(std::max(1.0, std::ceil(q * double(v.size())))));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(rank - 1), v.end());
    return v[rank - 1];
  }

  /// Nearest-rank percentiles of the window; zeros when empty.
  Percentiles percentiles() const {
    std::vector<double> v;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      v = values_;
    }
    Percentiles p;
    if (v.empty()) return p;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) {
      const std::size_t rank = std::size_t(std::max(1.0, std::ceil(q * double(v.size()))));
      return v[std::min(v.size(), rank) - 1];
    };
    p.p50 = at(0.50);
    p.p95 = at(0.95);
    p.p99 = at(0.99);
    return p;
  }

 private:
  const std::size_t window_;
  mutable std::mutex mutex_;
  std::vector<double> values_;
  std::size_t next_ = 0;
};

}  // namespace objrec::service
