#include <punctual/store/MemoryHistoryStore.hpp>

#include <algorithm>
#include <stdexcept>

#include "StoreText.hpp"
#include "StoreValidation.hpp"

namespace punctual {

using namespace store_detail;

namespace {

bool is_open(TaskState state) { return state == TaskState::Started || state == TaskState::AtGoal; }

// The auxiliary history's notion of a route: environment, home and goal.
AuxiliaryRecord trip_probe(const std::string& environment, const Station& home,
                           const Station& goal) {
  AuxiliaryRecord probe;
  probe.environment = environment;
  probe.home = home;
  probe.goal = goal;
  return probe;
}

}  // namespace

MemoryHistoryStore::EnvState& MemoryHistoryStore::ensure_environment(const std::string& id) {
  auto it = environments_.find(id);
  if (it == environments_.end()) {
    EnvState state;
    state.settings.id = id;
    it = environments_.emplace(id, std::move(state)).first;
  }
  return it->second;
}

std::size_t MemoryHistoryStore::find_or_add_route(const RouteKey& key, const MatchingRule& rule) {
  for (std::size_t i = 0; i < routes_.size(); ++i) {
    if (route_matches(key, routes_[i].key, rule)) return i;
  }
  Route route;
  route.key = key;
  routes_.push_back(std::move(route));
  return routes_.size() - 1;
}

std::vector<std::size_t> MemoryHistoryStore::matching_routes(const RouteKey& key,
                                                             const MatchingRule& rule) const {
  std::vector<std::size_t> found;
  for (std::size_t i = 0; i < routes_.size(); ++i) {
    if (route_matches(key, routes_[i].key, rule)) found.push_back(i);
  }
  return found;
}

HistoryRecord MemoryHistoryStore::as_stored(const Stored& stored) const {
  HistoryRecord record = stored.record;
  record.route = routes_[stored.route].key;
  return record;
}

void MemoryHistoryStore::erase_record(std::int64_t seq, std::set<std::size_t>* changed) {
  const auto it = history_.find(seq);
  if (it == history_.end()) return;
  if (changed != nullptr) changed->insert(it->second.route);
  routes_[it->second.route].records.erase(seq);
  environments_.at(it->second.record.route.environment).records.erase(seq);
  history_ids_.erase(it->second.record.task_id);
  history_.erase(it);
}

void MemoryHistoryStore::trim_route(std::size_t route, std::set<std::size_t>* changed) {
  std::optional<std::int64_t> capacity = routes_[route].capacity;
  // With the route scope the environment's capacity bounds each route as well.
  const Environment& env = environments_.at(routes_[route].key.environment).settings;
  if (env.history_capacity_scope == HistoryCapacityScope::Route) {
    capacity = capacity ? std::min(*capacity, env.history_capacity) : env.history_capacity;
  }
  if (!capacity) return;
  while (static_cast<std::int64_t>(routes_[route].records.size()) > *capacity) {
    erase_record(*routes_[route].records.begin(), changed);
  }
}

void MemoryHistoryStore::trim_environment(EnvState& env, std::set<std::size_t>* changed) {
  if (env.settings.history_capacity_scope == HistoryCapacityScope::Route) {
    for (std::size_t i = 0; i < routes_.size(); ++i) {
      if (routes_[i].key.environment == env.settings.id) trim_route(i, changed);
    }
    return;
  }
  while (static_cast<std::int64_t>(env.records.size()) > env.settings.history_capacity) {
    erase_record(*env.records.begin(), changed);
  }
}

void MemoryHistoryStore::put_environment(const Environment& environment) {
  validate_environment(environment);
  std::lock_guard<std::mutex> lock(mutex_);
  EnvState& env = ensure_environment(environment.id);
  env.settings = environment;
  trim_environment(env);
}

std::optional<Environment> MemoryHistoryStore::environment(const std::string& id) {
  require_id(id, "environment");
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = environments_.find(id);
  if (it == environments_.end()) return std::nullopt;
  return it->second.settings;
}

void MemoryHistoryStore::set_route_capacity(const RouteKey& route, const MatchingRule& rule,
                                            std::optional<std::int64_t> capacity) {
  validate_rule(rule);
  validate_route_key(route);
  validate_capacity(capacity);
  std::lock_guard<std::mutex> lock(mutex_);
  ensure_environment(route.environment);
  const std::size_t index = find_or_add_route(route, rule);
  routes_[index].capacity = capacity;
  trim_route(index);
}

std::optional<RouteStatistics> MemoryHistoryStore::route_statistics(const RouteKey& route,
                                                                    const MatchingRule& rule) {
  validate_rule(rule);
  validate_route_key(route);
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<HistoryRecord> records;
  for (std::size_t index : matching_routes(route, rule)) {
    for (std::int64_t seq : routes_[index].records) records.push_back(history_.at(seq).record);
  }
  return compute_statistics(records);
}

std::vector<HistoryRecord> MemoryHistoryStore::route_records(const RouteKey& route,
                                                             const MatchingRule& rule) {
  validate_rule(rule);
  validate_route_key(route);
  std::lock_guard<std::mutex> lock(mutex_);
  std::set<std::int64_t> seqs;
  for (std::size_t index : matching_routes(route, rule)) {
    seqs.insert(routes_[index].records.begin(), routes_[index].records.end());
  }
  std::vector<HistoryRecord> records;
  records.reserve(seqs.size());
  for (std::int64_t seq : seqs) records.push_back(as_stored(history_.at(seq)));
  return records;
}

std::int64_t MemoryHistoryStore::history_size(const std::string& environment) {
  require_id(environment, "environment");
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = environments_.find(environment);
  return it == environments_.end() ? 0 : static_cast<std::int64_t>(it->second.records.size());
}

std::vector<RouteSummary> MemoryHistoryStore::routes(const std::string& environment) {
  require_id(environment, "environment");
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<RouteSummary> out;
  for (const Route& r : routes_) {
    if (r.key.environment != environment || r.records.empty()) continue;
    out.push_back(RouteSummary{r.key, static_cast<std::int64_t>(r.records.size())});
  }
  return out;
}

std::vector<AuxiliaryRecord> MemoryHistoryStore::auxiliary_records(
    const RouteKey& route, const MatchingRule& rule, const AuxiliaryCriterion& criterion) {
  validate_rule(rule);
  validate_route_key(route);
  validate_criterion(criterion);
  if (criterion.kind == CriterionKind::None) return {};
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<AuxiliaryRecord> records;
  for (const Trip& trip : trips_) {
    if (!auxiliary_matches(route, trip_probe(trip.environment, trip.home, trip.goal), rule)) {
      continue;
    }
    for (const std::string& task_id : trip.records) {
      AuxiliaryRecord record = auxiliary_.at(task_id).second;
      record.home = trip.home;
      record.goal = trip.goal;
      records.push_back(std::move(record));
    }
  }
  const auto env = environments_.find(route.environment);
  const std::string zone = env == environments_.end() ? "UTC" : env->second.settings.time_zone;
  return select_auxiliary(std::move(records), criterion, zone);
}

bool MemoryHistoryStore::add_history_locked(const HistoryRecord& record,
                                            const MatchingRule& rule,
                                            std::set<std::size_t>* changed) {
  if (history_ids_.count(record.task_id) != 0) return false;
  EnvState& env = ensure_environment(record.route.environment);
  const std::size_t route = find_or_add_route(record.route, rule);
  const std::int64_t seq = next_seq_++;
  Stored stored{route, record};
  stored.record.started_at_s = round_to_micros(record.started_at_s);
  history_.emplace(seq, std::move(stored));
  history_ids_.emplace(record.task_id, seq);
  routes_[route].records.insert(seq);
  env.records.insert(seq);
  if (changed != nullptr) changed->insert(route);
  // The route's own capacity first: replacing its oldest record leaves the environment's
  // count unchanged. Then the environment's capacity, over all its routes.
  trim_route(route, changed);
  trim_environment(env, changed);
  return true;
}

bool MemoryHistoryStore::add_history(const HistoryRecord& record, const MatchingRule& rule) {
  validate_rule(rule);
  validate_history_record(record);
  std::lock_guard<std::mutex> lock(mutex_);
  return add_history_locked(record, rule);
}

bool MemoryHistoryStore::add_auxiliary_locked(const AuxiliaryRecord& record,
                                              const MatchingRule& rule) {
  if (auxiliary_.count(record.task_id) != 0) return false;
  ensure_environment(record.environment);
  const RouteKey query{record.environment, record.home, record.goal, ""};
  std::size_t trip = trips_.size();
  for (std::size_t i = 0; i < trips_.size(); ++i) {
    if (auxiliary_matches(query, trip_probe(trips_[i].environment, trips_[i].home,
                                            trips_[i].goal), rule)) {
      trip = i;
      break;
    }
  }
  if (trip == trips_.size()) trips_.push_back(Trip{record.environment, record.home, record.goal, {}});
  AuxiliaryRecord stored = record;
  stored.started_at_s = round_to_micros(record.started_at_s);
  auxiliary_.emplace(record.task_id, std::make_pair(trip, std::move(stored)));
  trips_[trip].records.push_back(record.task_id);
  if (auxiliary_cap_) auxiliary_capped_ += trim_trip(trips_[trip], std::nullopt, auxiliary_cap_);
  return true;
}

std::int64_t MemoryHistoryStore::trim_trip(Trip& trip, std::optional<double> cutoff_s,
                                           std::optional<std::int64_t> keep) {
  if (keep && static_cast<std::int64_t>(trip.records.size()) <= *keep && !cutoff_s) return 0;
  // Newest first, ties by task id: the order of the index auxiliary_trip (and of
  // select_auxiliary), so "the latest K" are the first K.
  std::vector<std::pair<double, std::string>> order;
  order.reserve(trip.records.size());
  for (const std::string& id : trip.records) {
    order.emplace_back(auxiliary_.at(id).second.started_at_s, id);
  }
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  const double cutoff = cutoff_s ? round_to_micros(*cutoff_s) : 0.0;
  std::set<std::string> gone;
  std::int64_t kept = 0;
  for (const auto& [started_at_s, id] : order) {
    if ((cutoff_s && started_at_s < cutoff) || (keep && kept >= *keep)) {
      gone.insert(id);
    } else {
      ++kept;
    }
  }
  if (gone.empty()) return 0;
  trip.records.erase(std::remove_if(trip.records.begin(), trip.records.end(),
                                    [&gone](const std::string& id) { return gone.count(id) != 0; }),
                     trip.records.end());
  for (const std::string& id : gone) auxiliary_.erase(id);
  return static_cast<std::int64_t>(gone.size());
}

std::int64_t MemoryHistoryStore::apply_auxiliary_retention(const AuxiliaryRetention& retention) {
  validate_auxiliary_retention(retention);
  std::lock_guard<std::mutex> lock(mutex_);
  std::int64_t removed = auxiliary_capped_;
  auxiliary_capped_ = 0;
  if (!retention.cutoff_s && !retention.max_per_trip) return removed;
  for (Trip& trip : trips_) {
    if (!retention.environments.empty() &&
        std::find(retention.environments.begin(), retention.environments.end(),
                  trip.environment) == retention.environments.end()) {
      continue;
    }
    removed += trim_trip(trip, retention.cutoff_s, retention.max_per_trip);
  }
  return removed;
}

void MemoryHistoryStore::set_auxiliary_max_per_trip(std::optional<std::int64_t> max_per_trip) {
  if (max_per_trip && *max_per_trip < 1) {
    throw std::invalid_argument("auxiliary_max_per_trip: must be >= 1, got " +
                                std::to_string(*max_per_trip));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  auxiliary_cap_ = max_per_trip;
  if (!auxiliary_cap_) return;
  for (Trip& trip : trips_) auxiliary_capped_ += trim_trip(trip, std::nullopt, auxiliary_cap_);
}

bool MemoryHistoryStore::add_auxiliary(const AuxiliaryRecord& record, const MatchingRule& rule) {
  validate_rule(rule);
  validate_auxiliary_record(record);
  std::lock_guard<std::mutex> lock(mutex_);
  return add_auxiliary_locked(record, rule);
}

bool MemoryHistoryStore::start_task(const TaskStarted& started,
                                    const std::optional<HistorySnapshot>& snapshot) {
  validate_started(started);
  if (snapshot) validate_snapshot(*snapshot);
  std::lock_guard<std::mutex> lock(mutex_);
  if (tasks_.count(started.task_id) != 0) return false;
  ensure_environment(started.route.environment);
  TaskEntry entry;
  entry.seq = next_seq_++;
  entry.row.started = started;
  entry.row.started.started_at_s = round_to_micros(started.started_at_s);
  entry.row.snapshot = snapshot;
  tasks_.emplace(started.task_id, std::move(entry));
  return true;
}

bool MemoryHistoryStore::record_goal(const GoalReached& goal, const Prediction& prediction) {
  validate_goal(goal);
  validate_prediction(prediction);
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = tasks_.find(goal.task_id);
  if (it == tasks_.end() || it->second.row.state != TaskState::Started) return false;
  it->second.row.state = TaskState::AtGoal;
  it->second.row.goal = goal;
  it->second.row.prediction = prediction;
  return true;
}

bool MemoryHistoryStore::finish_task(const TaskResult& result, const Bookkeeping& booking,
                                     const MatchingRule& rule) {
  return finish_task_reporting(result, booking, rule).written;
}

FinishReport MemoryHistoryStore::finish_task_reporting(const TaskResult& result,
                                                       const Bookkeeping& booking,
                                                       const MatchingRule& rule) {
  validate_rule(rule);
  validate_booking(result, booking);
  std::lock_guard<std::mutex> lock(mutex_);
  FinishReport report;
  auto it = tasks_.find(result.task_id);
  if (it != tasks_.end() && it->second.row.state == TaskState::Finished) return report;
  if (it == tasks_.end()) {
    ensure_environment(result.route.environment);
    TaskEntry entry;
    entry.seq = next_seq_++;
    entry.row.started.task_id = result.task_id;
    entry.row.started.route = result.route;
    entry.row.started.known_obstacles = result.known_obstacles;
    entry.row.started.deadline_s = result.deadline_s;
    entry.row.started.started_at_s = round_to_micros(result.started_at_s);
    it = tasks_.emplace(result.task_id, std::move(entry)).first;
  }
  TaskRow& row = it->second.row;
  row.state = TaskState::Finished;
  note_ended(it);
  // The task keeps one route, start and deadline: those it started with.
  TaskResult kept = result;
  kept.route = row.started.route;
  kept.started_at_s = row.started.started_at_s;
  kept.deadline_s = row.started.deadline_s;
  kept.known_obstacles = row.started.known_obstacles;
  row.result = std::move(kept);
  row.prediction_correct = booking.prediction_correct;
  // Inputs were validated above, so nothing below can fail half-way.
  std::set<std::size_t> changed;
  if (booking.main_record) add_history_locked(*booking.main_record, rule, &changed);
  if (booking.auxiliary_record) add_auxiliary_locked(*booking.auxiliary_record, rule);
  report.written = true;
  for (std::size_t route : changed) report.changed_routes.push_back(routes_[route].key);
  return report;
}

bool MemoryHistoryStore::abandon_task(const std::string& task_id) {
  require_id(task_id, "task_id");
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = tasks_.find(task_id);
  if (it == tasks_.end() || !is_open(it->second.row.state)) return false;
  it->second.row.state = TaskState::Abandoned;
  note_ended(it);
  return true;
}

std::optional<TaskRow> MemoryHistoryStore::task(const std::string& task_id) {
  require_id(task_id, "task_id");
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = tasks_.find(task_id);
  if (it == tasks_.end()) return std::nullopt;
  return it->second.row;
}

std::vector<TaskRow> MemoryHistoryStore::open_tasks() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<const TaskEntry*> open;
  for (const auto& [id, entry] : tasks_) {
    if (is_open(entry.row.state)) open.push_back(&entry);
  }
  std::sort(open.begin(), open.end(), [](const TaskEntry* a, const TaskEntry* b) {
    if (a->row.started.started_at_s != b->row.started.started_at_s) {
      return a->row.started.started_at_s < b->row.started.started_at_s;
    }
    return a->seq < b->seq;
  });
  std::vector<TaskRow> rows;
  rows.reserve(open.size());
  for (const TaskEntry* entry : open) rows.push_back(entry->row);
  return rows;
}

EnvironmentSummary MemoryHistoryStore::summary(const std::string& environment) {
  require_id(environment, "environment");
  std::lock_guard<std::mutex> lock(mutex_);
  EnvironmentSummary s;
  s.environment = environment;
  for (const auto& [id, entry] : tasks_) {
    const TaskRow& row = entry.row;
    if (row.started.route.environment != environment) continue;
    ++s.tasks_started;
    if (row.state == TaskState::Finished) ++s.tasks_finished;
    if (row.state == TaskState::Abandoned) ++s.abandoned;
    if (row.prediction && row.prediction->mode == Mode::Prediction) ++s.predictions;
    if (row.prediction && row.prediction->mode == Mode::Learning) ++s.learning;
    if (row.prediction_correct) {
      ++s.judged;
      if (*row.prediction_correct) ++s.correct;
    }
  }
  s.correct_rate = s.judged == 0 ? 0.0 : static_cast<double>(s.correct) /
                                             static_cast<double>(s.judged);
  return s;
}

StoreImage MemoryHistoryStore::image(std::size_t recent_ended) {
  std::vector<std::string> environment_ids;
  StoreImage image;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, env] : environments_) {
      image.environments.push_back(env.settings);
      environment_ids.push_back(id);
    }
    for (const Route& route : routes_) {
      if (route.capacity) image.route_capacities.emplace_back(route.key, *route.capacity);
    }
    for (const auto& [seq, stored] : history_) image.history.push_back(as_stored(stored));
    for (const auto& [id, entry] : auxiliary_) image.auxiliary.push_back(entry.second);
    std::sort(image.auxiliary.begin(), image.auxiliary.end(),
              [](const AuxiliaryRecord& a, const AuxiliaryRecord& b) {
                return a.started_at_s != b.started_at_s ? a.started_at_s < b.started_at_s
                                                        : a.task_id < b.task_id;
              });
    std::vector<const TaskEntry*> open;
    std::vector<const TaskEntry*> ended;
    for (const auto& [id, entry] : tasks_) {
      (is_open(entry.row.state) ? open : ended).push_back(&entry);
    }
    auto by_seq = [](const TaskEntry* a, const TaskEntry* b) { return a->seq < b->seq; };
    std::sort(ended.begin(), ended.end(), by_seq);
    if (ended.size() > recent_ended) {
      ended.erase(ended.begin(), ended.end() - static_cast<std::ptrdiff_t>(recent_ended));
    }
    open.insert(open.end(), ended.begin(), ended.end());
    std::sort(open.begin(), open.end(), by_seq);
    for (const TaskEntry* entry : open) image.tasks.push_back(entry->row);
  }
  for (const std::string& id : environment_ids) image.summaries.push_back(summary(id));
  return image;
}

bool MemoryHistoryStore::import_task(const TaskRow& row) {
  validate_started(row.started);
  std::lock_guard<std::mutex> lock(mutex_);
  if (tasks_.count(row.started.task_id) != 0) return false;
  ensure_environment(row.started.route.environment);
  TaskEntry entry;
  entry.seq = next_seq_++;
  entry.row = row;
  entry.row.started.started_at_s = round_to_micros(row.started.started_at_s);
  const auto it = tasks_.emplace(row.started.task_id, std::move(entry)).first;
  if (!is_open(it->second.row.state)) note_ended(it);
  return true;
}

void MemoryHistoryStore::note_ended(std::map<std::string, TaskEntry>::iterator task) {
  ended_.emplace(task->second.seq, task);  // a task abandoned, then finished: filed once
}

MemoryHistoryStore::Sizes MemoryHistoryStore::sizes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return Sizes{tasks_.size(), history_.size(), auxiliary_.size()};
}

std::size_t MemoryHistoryStore::forget_ended(std::size_t keep) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t gone = 0;
  while (ended_.size() > keep) {
    tasks_.erase(ended_.begin()->second);
    ended_.erase(ended_.begin());
    ++gone;
  }
  return gone;
}

}  // namespace punctual
