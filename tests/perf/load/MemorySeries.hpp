#pragma once
// The service's memory over a run: samples of /proc/<pid>/status and of the service's own
// sizes (its /metrics), written as CSV, and the figures of the steady part (growth slope,
// first against last medians). Header-only, for punctual-bench-load.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "HttpGet.hpp"

namespace punctual::bench {

/// What /proc/<pid>/status says of a process's memory.
struct ProcMemory {
  double rss_mib = NAN;    ///< VmRSS
  double anon_mib = NAN;   ///< RssAnon (heap, stacks, anonymous mappings)
  double file_mib = NAN;   ///< RssFile (the binary and its libraries)
  double shmem_mib = NAN;  ///< RssShmem (Fast DDS shared-memory segments)
  int threads = 0;         ///< Threads
};

/// Reads /proc/<pid>/status; NaN fields when the process is gone.
inline ProcMemory proc_memory(int pid) {
  ProcMemory m;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  auto mib = [&line](std::size_t skip) { return std::stod(line.substr(skip)) / 1024.0; };
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) m.rss_mib = mib(6);
    else if (line.rfind("RssAnon:", 0) == 0) m.anon_mib = mib(8);
    else if (line.rfind("RssFile:", 0) == 0) m.file_mib = mib(8);
    else if (line.rfind("RssShmem:", 0) == 0) m.shmem_mib = mib(9);
    else if (line.rfind("Threads:", 0) == 0) m.threads = std::stoi(line.substr(8));
  }
  return m;
}

/// The service's Prometheus exposition from 127.0.0.1:`port`/metrics, each family summed over
/// its labels (histogram series _bucket/_sum/_count kept apart); empty when unreachable.
inline std::map<std::string, double> scrape_metrics(int port) {
  std::map<std::string, double> out;
  const auto reply = punctual::test::http_get(port, "/metrics");
  if (!reply || reply->status != 200) return out;
  std::istringstream in(reply->body);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto name_end = line.find_first_of("{ ");
    const auto value_at = line.rfind(' ');
    if (name_end == std::string::npos || value_at == std::string::npos) continue;
    try {
      out[line.substr(0, name_end)] += std::stod(line.substr(value_at + 1));
    } catch (const std::exception&) {
      // NaN and +Inf parse; anything else is not a sample line
    }
  }
  return out;
}

/// One sample of the series.
struct MemorySample {
  double t_s = 0.0;     ///< seconds since the fleet started
  bool steady = false;  ///< after the warm-up
  ProcMemory proc;
  double cpu_s = 0.0;   ///< the service's utime + stime so far
  std::size_t started = 0;   ///< tasks the fleet started so far
  std::size_t finished = 0;  ///< tasks the fleet finished so far
  std::map<std::string, double> metrics;  ///< the service's own figures (scrape_metrics())
};

/// The service's figures written as columns, in this order: (metric family, column name,
/// divisor). Families the service does not export leave their column empty.
struct MetricColumn {
  const char* family;
  const char* column;
  double divisor;
};
inline const std::vector<MetricColumn>& metric_columns() {
  static const std::vector<MetricColumn> columns = {
      {"punctual_tasks_in_flight", "tasks_in_flight", 1.0},
      {"punctual_store_queue_depth", "store_queue", 1.0},
      {"punctual_store_memory_tasks", "memory_tasks", 1.0},
      {"punctual_store_memory_history_records", "memory_history", 1.0},
      {"punctual_store_memory_auxiliary_records", "memory_auxiliary", 1.0},
      {"punctual_heap_in_use_bytes", "heap_in_use_mib", 1024.0 * 1024.0},
      {"punctual_heap_free_bytes", "heap_free_mib", 1024.0 * 1024.0},
  };
  return columns;
}

/// The CSV header line (no newline).
inline std::string csv_header() {
  std::string h = "t_s,phase,rss_mib,anon_mib,file_mib,shmem_mib,threads,cpu_s,started,finished";
  for (const MetricColumn& c : metric_columns()) h += std::string(",") + c.column;
  return h;
}

/// One CSV line (no newline).
inline std::string csv_line(const MemorySample& s) {
  char head[256];
  std::snprintf(head, sizeof head, "%.1f,%s,%.2f,%.2f,%.2f,%.2f,%d,%.2f,%zu,%zu", s.t_s,
                s.steady ? "steady" : "warmup", s.proc.rss_mib, s.proc.anon_mib, s.proc.file_mib,
                s.proc.shmem_mib, s.proc.threads, s.cpu_s, s.started, s.finished);
  std::string line = head;
  for (const MetricColumn& c : metric_columns()) {
    line += ',';
    auto it = s.metrics.find(c.family);
    if (it == s.metrics.end()) continue;
    char cell[64];
    std::snprintf(cell, sizeof cell, c.divisor == 1.0 ? "%.0f" : "%.2f", it->second / c.divisor);
    line += cell;
  }
  return line;
}

/// Least-squares slope of y over x (units of y per unit of x); NaN below 2 points.
inline double slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return NAN;
  double mx = 0.0;
  double my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxy = 0.0;
  double sxx = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  return sxx == 0.0 ? NAN : sxy / sxx;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : (v[m - 1] + v[m]) / 2.0;
}

/// The figures of the steady part of a series (the samples after the warm-up).
struct GrowthFigures {
  std::size_t samples = 0;
  double span_s = 0.0;                ///< first to last steady sample
  double slope_mib_per_min = NAN;     ///< over the whole steady part
  double slope_last_half_mib_per_min = NAN;  ///< over its second half
  double edge_s = 0.0;                ///< length of the first and last parts compared
  double first_median_mib = NAN;      ///< median RSS of its first edge_s
  double last_median_mib = NAN;       ///< median RSS of its last edge_s
  double change_percent = NAN;        ///< last against first median
  double min_mib = NAN;
  double max_mib = NAN;
};

/// Growth of RSS over the steady samples; the first and last parts compared are
/// `edge_s` long (5 minutes), or a quarter of the steady span when that is shorter.
inline GrowthFigures growth(const std::vector<MemorySample>& series, double edge_s = 300.0) {
  GrowthFigures g;
  std::vector<double> t;
  std::vector<double> rss;
  for (const MemorySample& s : series) {
    if (!s.steady || std::isnan(s.proc.rss_mib)) continue;
    t.push_back(s.t_s);
    rss.push_back(s.proc.rss_mib);
  }
  g.samples = t.size();
  if (t.empty()) return g;
  g.span_s = t.back() - t.front();
  g.min_mib = *std::min_element(rss.begin(), rss.end());
  g.max_mib = *std::max_element(rss.begin(), rss.end());
  g.slope_mib_per_min = slope(t, rss) * 60.0;
  const double half = t.front() + g.span_s / 2.0;
  std::vector<double> t2;
  std::vector<double> r2;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= half) {
      t2.push_back(t[i]);
      r2.push_back(rss[i]);
    }
  }
  g.slope_last_half_mib_per_min = slope(t2, r2) * 60.0;
  g.edge_s = std::min(edge_s, g.span_s / 4.0);
  std::vector<double> first;
  std::vector<double> last;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] <= t.front() + g.edge_s) first.push_back(rss[i]);
    if (t[i] >= t.back() - g.edge_s) last.push_back(rss[i]);
  }
  g.first_median_mib = median(first);
  g.last_median_mib = median(last);
  g.change_percent = 100.0 * (g.last_median_mib - g.first_median_mib) / g.first_median_mib;
  return g;
}

}  // namespace punctual::bench
