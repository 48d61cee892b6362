#include <punctual/core/RateLimit.hpp>

#include <cmath>
#include <stdexcept>

namespace punctual {

RateLimiter::RateLimiter(std::size_t max_per_window, double window_s)
    : max_per_window_(max_per_window), window_s_(window_s) {
  if (max_per_window == 0) throw std::invalid_argument("max_per_window: must be > 0");
  if (!std::isfinite(window_s) || window_s <= 0.0) {
    throw std::invalid_argument("window_s: must be a finite number of seconds > 0");
  }
}

RateLimiter::Admission RateLimiter::admit(const std::string& key, double now_s) {
  Admission a;
  auto it = windows_.find(key);
  if (it == windows_.end()) {
    it = windows_.emplace(key, Window{now_s, 0, 0}).first;
  } else if (now_s >= it->second.start_s + window_s_) {
    a.suppressed = it->second.suppressed;
    a.window_s = a.suppressed == 0 ? 0.0 : window_s_;
    it->second = Window{now_s, 0, 0};
  }
  Window& w = it->second;
  if (w.passed < max_per_window_) {
    ++w.passed;
    a.pass = true;
  } else {
    ++w.suppressed;
  }
  return a;
}

std::vector<RateLimiter::Suppressed> RateLimiter::expire(double now_s) {
  std::vector<Suppressed> out;
  for (auto it = windows_.begin(); it != windows_.end();) {
    if (now_s < it->second.start_s + window_s_) {
      ++it;
      continue;
    }
    if (it->second.suppressed > 0) out.push_back({it->first, it->second.suppressed, window_s_});
    it = windows_.erase(it);
  }
  return out;
}

std::optional<double> RateLimiter::next_expiry() const {
  std::optional<double> next;
  for (const auto& [key, w] : windows_) {
    if (w.suppressed == 0) continue;
    const double end = w.start_s + window_s_;
    if (!next || end < *next) next = end;
  }
  return next;
}

Coalescer::Coalescer(double min_interval_s) : min_interval_s_(min_interval_s) {
  if (!std::isfinite(min_interval_s) || min_interval_s < 0.0) {
    throw std::invalid_argument("min_interval_s: must be a finite number of seconds >= 0");
  }
}

bool Coalescer::request(const std::string& key, double now_s) {
  auto it = keys_.find(key);
  if (it == keys_.end()) {
    keys_.emplace(key, Key{now_s, false});
    return true;
  }
  Key& k = it->second;
  if (k.pending) return false;
  if (now_s >= k.last_s + min_interval_s_) {
    k.last_s = now_s;
    return true;
  }
  k.pending = true;
  return false;
}

std::vector<std::string> Coalescer::due(double now_s) {
  std::vector<std::string> out;
  for (auto& [key, k] : keys_) {
    if (k.pending && now_s >= k.last_s + min_interval_s_) {
      k.pending = false;
      k.last_s = now_s;
      out.push_back(key);
    }
  }
  return out;
}

std::optional<double> Coalescer::next_due() const {
  std::optional<double> next;
  for (const auto& [key, k] : keys_) {
    if (!k.pending) continue;
    const double at = k.last_s + min_interval_s_;
    if (!next || at < *next) next = at;
  }
  return next;
}

}  // namespace punctual
