#include "RouteCache.hpp"

#include <algorithm>
#include <exception>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "EscapedLog.hpp"

#include "InputChecks.hpp"

namespace punctual::engine_detail {

RouteCache::RouteCache(HistoryStore& store, const MatchingRule& matching,
                       const std::map<std::string, AuxiliarySetting>& settings,
                       const std::map<std::string, AutoAuxiliary>& automatic,
                       std::uint64_t& store_errors, Log& log)
    : store_(store),
      matching_(matching),
      settings_(settings),
      automatic_(automatic),
      store_errors_(store_errors),
      log_(log) {}

AuxiliarySetting RouteCache::setting(const std::string& environment) const {
  auto it = settings_.find(environment);
  return it == settings_.end() ? AuxiliarySetting{} : it->second;
}

std::string RouteCache::acquire(const RouteKey& route) {
  std::string key = route_key(route);
  auto [it, inserted] = entries_.try_emplace(key);
  CacheEntry& entry = it->second;
  ++entry.users;
  if (inserted || !entry.loaded) {
    entry.route = route;
    try {
      fill(entry);
    } catch (const std::exception& e) {
      ++store_errors_;
      log_.error("event=store_failed op=load_route environment={} error=\"{}\"",
                 route.environment, e.what());
    }
  }
  return key;
}

void RouteCache::release(const std::string& key) {
  auto it = entries_.find(key);
  if (it == entries_.end()) return;
  if (it->second.users <= 1) {
    entries_.erase(it);
  } else {
    --it->second.users;
  }
}

std::optional<HistorySnapshot> RouteCache::snapshot(const std::string& key) const {
  auto it = entries_.find(key);
  if (it == entries_.end() || !it->second.loaded) return std::nullopt;
  return snapshot_now(it->second);
}

HistorySnapshot RouteCache::reload(std::string& key, const RouteKey& route,
                                   const std::string& task_id) {
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    key = acquire(route);
  } else {
    try {
      fill(it->second);
    } catch (const std::exception& e) {
      ++store_errors_;
      log_.error("event=store_failed op=load_route task={} error=\"{}\"", task_id, e.what());
    }
  }
  return snapshot_now(entries_[key]);
}

void RouteCache::fill(CacheEntry& entry) {
  entry.loaded = false;
  entry.current.statistics = store_.route_statistics(entry.route, matching_);
  entry.setting = setting(entry.route.environment);
  load_auxiliary(entry);
  entry.loaded = true;
}

void RouteCache::load_auxiliary(CacheEntry& entry) {
  HistorySnapshot& now = entry.current;
  now.auxiliary_enabled = entry.setting.enabled;
  now.criterion = entry.setting.criterion;
  now.correction = AuxiliaryCorrection{};
  now.option_corrections.clear();
  if (auto a = automatic_.find(entry.route.environment); a != automatic_.end()) {
    // Every candidate's correction, so that the goal can replay them all without the store.
    const std::vector<AuxiliaryCriterion>& options = a->second.options();
    std::vector<AuxiliaryCorrection> corrections(options.size());
    for (std::size_t i = 1; i < options.size(); ++i) {
      corrections[i] =
          apply_majority_rule(store_.auxiliary_records(entry.route, matching_, options[i]));
    }
    now.option_corrections = std::move(corrections);
    return;
  }
  if (entry.setting.enabled) {
    now.correction = apply_majority_rule(
        store_.auxiliary_records(entry.route, matching_, entry.setting.criterion));
  }
}

HistorySnapshot RouteCache::snapshot_now(const CacheEntry& entry) const {
  HistorySnapshot s = entry.current;
  if (auto a = automatic_.find(entry.route.environment); a != automatic_.end()) {
    // The automatic mechanism's choice moves with outcomes, not with the cache.
    s.auxiliary_enabled = a->second.enabled();
    s.criterion = a->second.current();
  }
  return s;
}

void RouteCache::refresh_after_booking(const std::string& environment,
                                       const Bookkeeping& booking, const FinishReport& report) {
  // A cached route's statistics are those of every stored route it matches: it changed
  // exactly when one of those did. A capacity limit that replaced an old record reports
  // that record's route too, so a full history costs one read per changed route, not one
  // per cached route.
  auto changed = [&](const RouteKey& route) {
    if (report.every_route) return true;
    return std::any_of(report.changed_routes.begin(), report.changed_routes.end(),
                       [&](const RouteKey& c) { return route_matches(route, c, matching_); });
  };
  for (auto& [key, entry] : entries_) {
    if (entry.route.environment != environment) continue;
    try {
      if (changed(entry.route)) {
        entry.current.statistics = store_.route_statistics(entry.route, matching_);
      }
      if (booking.auxiliary_record &&
          (entry.setting.enabled || automatic_.count(environment) != 0) &&
          auxiliary_matches(entry.route, *booking.auxiliary_record, matching_)) {
        load_auxiliary(entry);
      }
    } catch (const std::exception& e) {
      ++store_errors_;
      entry.loaded = false;
      log_.error("event=store_failed op=refresh_route environment={} error=\"{}\"",
                 environment, e.what());
    }
  }
}

std::size_t RouteCache::refill_all() {
  std::size_t refreshed = 0;
  for (auto& [key, entry] : entries_) {
    try {
      fill(entry);
      ++refreshed;
    } catch (const std::exception& e) {
      ++store_errors_;
      log_.error("event=store_failed op=load_route environment={} error=\"{}\"",
                 entry.route.environment, e.what());
    }
  }
  return refreshed;
}

std::size_t RouteCache::refill(const std::string& environment) {
  std::size_t refreshed = 0;
  for (auto& [key, entry] : entries_) {
    if (entry.route.environment != environment) continue;
    try {
      fill(entry);
      ++refreshed;
    } catch (const std::exception& e) {
      ++store_errors_;
      log_.error("event=store_failed op=load_route environment={} error=\"{}\"", environment,
                 e.what());
    }
  }
  return refreshed;
}

}  // namespace punctual::engine_detail
