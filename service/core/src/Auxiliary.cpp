#include <punctual/core/Auxiliary.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

namespace punctual {

namespace {

std::mutex& tz_mutex() {
  static std::mutex m;
  return m;
}

bool zone_exists(const std::string& zone) {
  if (zone.empty() || zone.find("..") != std::string::npos || zone.front() == '/') return false;
  std::ifstream f("/usr/share/zoneinfo/" + zone, std::ios::binary);
  char magic[4] = {};
  f.read(magic, 4);
  return f.good() && magic[0] == 'T' && magic[1] == 'Z' && magic[2] == 'i' && magic[3] == 'f';
}

}  // namespace

LocalTime to_local_time(double epoch_s, const std::string& time_zone) {
  if (!std::isfinite(epoch_s)) throw std::invalid_argument("to_local_time: time is not finite");
  // Beyond time_t the cast below is undefined behaviour; 1e15 s (about 31.7 million years)
  // is far beyond any robot's clock and well inside time_t and the calendar.
  if (std::fabs(epoch_s) > 1e15) {
    throw std::invalid_argument("to_local_time: time out of range, got " + std::to_string(epoch_s));
  }
  if (!zone_exists(time_zone)) {
    throw std::invalid_argument("unknown time zone '" + time_zone + "'");
  }
  const auto t = static_cast<std::time_t>(std::floor(epoch_s));
  std::tm tm{};
  {
    // localtime_r follows TZ; the process-wide variable is swapped under a lock and put back.
    std::lock_guard<std::mutex> lock(tz_mutex());
    const char* old = std::getenv("TZ");
    const std::optional<std::string> saved = old ? std::optional<std::string>(old) : std::nullopt;
    setenv("TZ", time_zone.c_str(), 1);
    tzset();
    localtime_r(&t, &tm);
    if (saved) {
      setenv("TZ", saved->c_str(), 1);
    } else {
      unsetenv("TZ");
    }
    tzset();
  }
  LocalTime lt;
  lt.minute_of_day = tm.tm_hour * 60 + tm.tm_min;
  lt.iso_weekday = tm.tm_wday == 0 ? 7 : tm.tm_wday;
  lt.month = tm.tm_mon + 1;
  return lt;
}

bool in_window(const TimeWindow& window, const LocalTime& t) {
  bool in_range = true;
  if (window.start_minute < window.end_minute) {
    in_range = t.minute_of_day >= window.start_minute && t.minute_of_day < window.end_minute;
  } else if (window.start_minute > window.end_minute) {
    in_range = t.minute_of_day >= window.start_minute || t.minute_of_day < window.end_minute;
  }
  if (!in_range) return false;
  if (window.weekday_mask != 0 && ((window.weekday_mask >> (t.iso_weekday - 1)) & 1U) == 0) {
    return false;
  }
  if (window.month_mask != 0 && ((window.month_mask >> (t.month - 1)) & 1U) == 0) {
    return false;
  }
  return true;
}

void validate_criterion(const AuxiliaryCriterion& criterion) {
  switch (criterion.kind) {
    case CriterionKind::None:
    case CriterionKind::All:
      return;
    case CriterionKind::LatestN:
      if (criterion.latest_n < 1) {
        throw std::invalid_argument("auxiliary.latest_n must be >= 1");
      }
      return;
    case CriterionKind::TimeWindow: {
      const TimeWindow& w = criterion.window;
      if (w.start_minute < 0 || w.start_minute > 1439) {
        throw std::invalid_argument("auxiliary.window.start_minute must be in 0..1439");
      }
      if (w.end_minute < 0 || w.end_minute > 1439) {
        throw std::invalid_argument("auxiliary.window.end_minute must be in 0..1439");
      }
      if ((w.weekday_mask & 0x80U) != 0) {
        throw std::invalid_argument("auxiliary.window.weekday_mask uses bits 0..6 only");
      }
      if ((w.month_mask & 0xF000U) != 0) {
        throw std::invalid_argument("auxiliary.window.month_mask uses bits 0..11 only");
      }
      return;
    }
  }
  throw std::invalid_argument("auxiliary.criterion is not a known kind");
}

const char* to_string(CriterionKind kind) {
  switch (kind) {
    case CriterionKind::None: return "none";
    case CriterionKind::LatestN: return "latest_n";
    case CriterionKind::All: return "all";
    case CriterionKind::TimeWindow: return "time_window";
  }
  return "invalid";
}

CriterionKind parse_criterion_kind(const std::string& name) {
  for (CriterionKind k : {CriterionKind::None, CriterionKind::LatestN, CriterionKind::All,
                          CriterionKind::TimeWindow}) {
    if (name == to_string(k)) return k;
  }
  throw std::invalid_argument("unknown auxiliary criterion '" + name +
                              "' (expected none, latest_n, all or time_window)");
}

const char* to_string(MajorityClass c) {
  switch (c) {
    case MajorityClass::Empty: return "empty";
    case MajorityClass::Same: return "same";
    case MajorityClass::More: return "more";
    case MajorityClass::Fewer: return "fewer";
    case MajorityClass::Tie: return "tie";
  }
  return "invalid";
}

AuxiliaryCorrection apply_majority_rule(const std::vector<AuxiliaryRecord>& records) {
  AuxiliaryCorrection result;
  result.records = records.size();
  if (records.empty()) return result;

  std::size_t more = 0, same = 0, fewer = 0;
  double more_sum = 0.0, fewer_sum = 0.0;
  for (const AuxiliaryRecord& r : records) {
    if (!std::isfinite(r.dif_time_s)) {
      throw std::invalid_argument("auxiliary record " + r.task_id + ": dif_time_s is not finite");
    }
    if (r.dif_obstacles > 0) {
      ++more;
      more_sum += r.dif_time_s;
    } else if (r.dif_obstacles < 0) {
      ++fewer;
      fewer_sum += r.dif_time_s;
    } else {
      ++same;
    }
  }
  const std::size_t top = std::max({more, same, fewer});
  const int leaders = (more == top) + (same == top) + (fewer == top);
  if (leaders > 1) {
    result.winner = MajorityClass::Tie;
    result.winning = top;
    return result;
  }
  result.winning = top;
  if (same == top) {
    result.winner = MajorityClass::Same;
  } else if (more == top) {
    result.winner = MajorityClass::More;
    result.correction_s = more_sum / static_cast<double>(more);
  } else {
    result.winner = MajorityClass::Fewer;
    result.correction_s = fewer_sum / static_cast<double>(fewer);
  }
  return result;
}

std::vector<AuxiliaryRecord> select_auxiliary(std::vector<AuxiliaryRecord> records,
                                              const AuxiliaryCriterion& criterion,
                                              const std::string& time_zone) {
  validate_criterion(criterion);
  if (criterion.kind == CriterionKind::None) return {};
  std::sort(records.begin(), records.end(), [](const AuxiliaryRecord& a, const AuxiliaryRecord& b) {
    if (a.started_at_s != b.started_at_s) return a.started_at_s > b.started_at_s;
    return a.task_id < b.task_id;
  });
  if (criterion.kind == CriterionKind::LatestN) {
    if (records.size() > static_cast<std::size_t>(criterion.latest_n)) {
      records.resize(static_cast<std::size_t>(criterion.latest_n));
    }
    return records;
  }
  if (criterion.kind == CriterionKind::TimeWindow) {
    std::vector<AuxiliaryRecord> kept;
    for (AuxiliaryRecord& r : records) {
      if (in_window(criterion.window, to_local_time(r.started_at_s, time_zone))) {
        kept.push_back(std::move(r));
      }
    }
    return kept;
  }
  return records;
}

}  // namespace punctual
