#include <punctual/store/WriteBehindStore.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>

#include <punctual/core/Printable.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "Journal.hpp"
#include "StoreValidation.hpp"

namespace punctual {

using store_detail::JournalEntry;
using store_detail::JournalOp;

namespace {

std::string errno_text() { return std::strerror(errno); }

// What one task row adds to its environment's running figures (as the tasks table's
// trigger counts them).
struct Contribution {
  std::int64_t started = 0, finished = 0, predictions = 0, learning = 0, judged = 0,
               correct = 0, abandoned = 0;
};

Contribution contribution_of(const std::optional<TaskRow>& row) {
  Contribution c;
  if (!row) return c;
  c.started = 1;
  c.finished = row->state == TaskState::Finished ? 1 : 0;
  c.abandoned = row->state == TaskState::Abandoned ? 1 : 0;
  c.predictions = row->prediction && row->prediction->mode == Mode::Prediction ? 1 : 0;
  c.learning = row->prediction && row->prediction->mode == Mode::Learning ? 1 : 0;
  c.judged = row->prediction_correct ? 1 : 0;
  c.correct = row->prediction_correct && *row->prediction_correct ? 1 : 0;
  return c;
}

void add_to(EnvironmentSummary& s, const Contribution& before, const Contribution& after) {
  auto move = [](std::uint64_t& field, std::int64_t delta) {
    field = static_cast<std::uint64_t>(static_cast<std::int64_t>(field) + delta);
  };
  move(s.tasks_started, after.started - before.started);
  move(s.tasks_finished, after.finished - before.finished);
  move(s.predictions, after.predictions - before.predictions);
  move(s.learning, after.learning - before.learning);
  move(s.judged, after.judged - before.judged);
  move(s.correct, after.correct - before.correct);
  move(s.abandoned, after.abandoned - before.abandoned);
}

}  // namespace

void validate_config(const WriteBehindConfig& c) {
  if (c.journal_dir.empty()) throw std::invalid_argument("journal_dir: must not be empty");
  if (c.max_queued == 0) throw std::invalid_argument("max_queued: must be >= 1");
  if (c.batch_max < 1 || c.batch_max > 4096) {
    throw std::invalid_argument("batch_max: must be within 1..4096");
  }
  if (c.sync_interval.count() < 1) throw std::invalid_argument("sync_interval: must be >= 1 ms");
  if (c.retry_min.count() < 1) throw std::invalid_argument("retry_min: must be >= 1 ms");
  if (c.retry_max < c.retry_min) throw std::invalid_argument("retry_max: must be >= retry_min");
  if (c.auxiliary_max_per_trip && *c.auxiliary_max_per_trip < 1) {
    throw std::invalid_argument("auxiliary_max_per_trip: must be >= 1");
  }
}

class WriteBehindStore::Impl {
 public:
  Impl(HistoryStore& durable, const MatchingRule& rule, WriteBehindConfig config,
       std::shared_ptr<spdlog::logger> logger)
      : durable_(durable),
        rule_(rule),
        config_(std::move(config)),
        log_(logger ? std::move(logger) : spdlog::default_logger()) {
    validate_config(config_);
    copy_.set_auxiliary_max_per_trip(config_.auxiliary_max_per_trip);
    open_directory();
    load_image();
    replay_journal();
    writer_ = std::thread([this] { run(); });
  }

  ~Impl() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    if (writer_.joinable()) writer_.join();
    if (journal_fd_ >= 0) {
      ::fdatasync(journal_fd_);
      ::close(journal_fd_);
    }
    if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
  }

  MemoryHistoryStore& copy() { return copy_; }

  /// Applies `entry` to the copy; when it changed something, journals and queues it.
  /// `report`, when given, receives what a FinishTask entry changed in the copy's history;
  /// `removed`, what an AuxiliaryRetention entry removed from the copy.
  bool write(JournalEntry entry, FinishReport* report = nullptr, std::int64_t* removed = nullptr) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string task = store_detail::task_of(entry);
    std::optional<TaskRow> before;
    if (!task.empty()) before = copy_.task(task);
    bool changed = true;
    if (entry.op == JournalOp::AuxiliaryRetention) {
      // Always journaled: the durable store may hold records the copy's cap dropped.
      const std::int64_t n = copy_.apply_auxiliary_retention(entry.retention);
      if (removed != nullptr) *removed = n;
    } else {
      changed = store_detail::apply(copy_, entry, report);
    }
    if (!changed) return false;
    if (!task.empty()) count_change(entry, before, copy_.task(task));
    entry.seq = ++last_seq_;
    append_locked(entry);
    if (queue_.size() < config_.max_queued && !spilled_) {
      queue_.push_back(std::move(entry));
    } else {
      spilled_ = true;  // the journal holds it; the writer reads it back
    }
    ++pending_;
    wake_.notify_all();
    return true;
  }

  EnvironmentSummary summary(const std::string& environment) {
    std::lock_guard<std::mutex> lock(mutex_);
    EnvironmentSummary s;
    if (auto it = figures_.find(environment); it != figures_.end()) s = it->second;
    s.environment = environment;
    s.rejected_messages = 0;
    s.correct_rate = s.judged == 0 ? 0.0
                                   : static_cast<double>(s.correct) / static_cast<double>(s.judged);
    return s;
  }

  bool flush(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return drained_.wait_for(lock, timeout, [this] { return pending_ == 0; });
  }

  void set_write_observer(std::function<void(std::chrono::duration<double>)> observer) {
    std::lock_guard<std::mutex> lock(mutex_);
    observer_ = std::move(observer);
  }

  WriteBehindStats stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    WriteBehindStats s = stats_;
    s.pending = pending_;
    const MemoryHistoryStore::Sizes held = copy_.sizes();
    s.memory_tasks = held.tasks;
    s.memory_history = held.history;
    s.memory_auxiliary = held.auxiliary;
    return s;
  }

 private:
  void open_directory() {
    // mkdir -p
    for (std::size_t at = 1; at != std::string::npos;) {
      at = config_.journal_dir.find('/', at + 1);
      const std::string part = config_.journal_dir.substr(0, at);
      if (::mkdir(part.c_str(), 0750) != 0 && errno != EEXIST) {
        throw StoreError("journal: cannot create " + part + ": " + errno_text());
      }
    }
    const std::string lock_path = config_.journal_dir + "/lock";
    lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0640);
    if (lock_fd_ < 0) throw StoreError("journal: cannot open " + lock_path + ": " + errno_text());
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
      throw StoreError("journal: " + config_.journal_dir +
                       " is in use by another process (one service per journal directory)");
    }
    journal_path_ = config_.journal_dir + "/journal.jsonl";
    applied_path_ = config_.journal_dir + "/written";
    rejected_path_ = config_.journal_dir + "/rejected.jsonl";
    std::ifstream applied(applied_path_);
    if (applied) applied >> written_seq_;
    saved_mark_ = written_seq_;
  }

  void load_image() {
    const StoreImage image = durable_.image(config_.remembered_tasks);
    for (const Environment& env : image.environments) copy_.put_environment(env);
    for (const auto& [route, capacity] : image.route_capacities) {
      copy_.set_route_capacity(route, rule_, capacity);
    }
    for (const HistoryRecord& record : image.history) copy_.add_history(record, rule_);
    for (const AuxiliaryRecord& record : image.auxiliary) copy_.add_auxiliary(record, rule_);
    for (const TaskRow& row : image.tasks) copy_.import_task(row);
    for (const EnvironmentSummary& s : image.summaries) figures_[s.environment] = s;
    log_->info("event=write_behind_loaded environments={} history={} auxiliary={} tasks={}",
               image.environments.size(), image.history.size(), image.auxiliary.size(),
               image.tasks.size());
  }

  // Entries of an earlier run the durable store had not confirmed: applied to the copy
  // (they are in the durable store's image already when they were written after all:
  // every call is idempotent) and queued again.
  void replay_journal() {
    std::vector<JournalEntry> tail = read_journal(written_seq_, SIZE_MAX);
    std::set<std::string> asked;
    for (JournalEntry& entry : tail) {
      const std::string task = store_detail::task_of(entry);
      if (!task.empty() && asked.insert(task).second && !copy_.task(task)) {
        // Ended long ago, or not in the image's window: its row as the durable store has it.
        if (auto row = durable_.task(task)) copy_.import_task(*row);
      }
      std::optional<TaskRow> before;
      if (!task.empty()) before = copy_.task(task);
      try {
        if (store_detail::apply(copy_, entry) && !task.empty()) {
          count_change(entry, before, copy_.task(task));
        }
      } catch (const std::invalid_argument& e) {
        log_->error("event=journal_entry_refused seq={} op={} error=\"{}\"", entry.seq,
                    store_detail::to_string(entry.op), printable(e.what()));
      }
      last_seq_ = std::max(last_seq_, entry.seq);
      ++stats_.replayed;
    }
    last_seq_ = std::max(last_seq_, written_seq_);
    pending_ = tail.size();
    if (tail.size() > config_.max_queued) {
      tail.resize(config_.max_queued);
      spilled_ = true;
    }
    for (JournalEntry& e : tail) queue_.push_back(std::move(e));
    journal_fd_ = ::open(journal_path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0640);
    if (journal_fd_ < 0) {
      throw StoreError("journal: cannot open " + journal_path_ + ": " + errno_text());
    }
    struct stat file {};
    if (::fstat(journal_fd_, &file) == 0) journal_bytes_ = static_cast<std::uint64_t>(file.st_size);
    if (stats_.replayed > 0) {
      log_->warn("event=journal_replayed entries={} first_seq={} last_seq={}", stats_.replayed,
                 written_seq_ + 1, last_seq_);
    }
  }

  // Entries after `after`, in order, at most `limit`. A last line without its newline was
  // cut by a kill while being written: its write never returned, so it is not taken.
  std::vector<JournalEntry> read_journal(std::uint64_t after, std::size_t limit) {
    std::vector<JournalEntry> entries;
    std::ifstream in(journal_path_, std::ios::binary);
    if (!in) return entries;
    std::string line;
    std::size_t number = 0;
    while (entries.size() < limit && std::getline(in, line)) {
      ++number;
      if (in.eof()) {
        log_->warn("event=journal_torn_line line={} bytes={}", number, line.size());
        break;
      }
      if (line.empty()) continue;
      JournalEntry e;
      try {
        e = store_detail::decode(line);
      } catch (const std::exception& error) {
        throw StoreError("journal: " + journal_path_ + " line " + std::to_string(number) +
                         ": " + error.what());
      }
      if (e.seq > after) entries.push_back(std::move(e));
    }
    return entries;
  }

  void count_change(const JournalEntry& entry, const std::optional<TaskRow>& before,
                    const std::optional<TaskRow>& after) {
    const std::string& env = after ? after->started.route.environment
                                   : (entry.op == JournalOp::FinishTask
                                          ? entry.result.route.environment
                                          : entry.started.route.environment);
    add_to(figures_[env], contribution_of(before), contribution_of(after));
  }

  void append_locked(const JournalEntry& entry) {
    std::string line = store_detail::encode(entry);
    line += '\n';
    const char* data = line.data();
    std::size_t left = line.size();
    while (left > 0) {
      const ssize_t n = ::write(journal_fd_, data, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        throw StoreError("journal: cannot append to " + journal_path_ + ": " + errno_text());
      }
      data += n;
      left -= static_cast<std::size_t>(n);
    }
    dirty_ = true;
    journal_bytes_ += line.size();
    ++stats_.journaled;
  }

  // ---- the writer thread ----

  void run() {
    using Clock = std::chrono::steady_clock;
    std::chrono::milliseconds backoff = config_.retry_min;
    Clock::time_point next_attempt = Clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      wake_.wait_for(lock, config_.sync_interval, [&] {
        return stop_ || dirty_ || (pending_ > 0 && Clock::now() >= next_attempt);
      });
      if (dirty_) {
        dirty_ = false;
        const int fd = journal_fd_;
        lock.unlock();
        ::fdatasync(fd);
        lock.lock();
      }
      if (stop_) {
        // Stopped: the mark says what was written, so that a restart replays none of it.
        if (written_seq_ != saved_mark_) save_written(written_seq_);
        return;
      }
      if (pending_ == 0 || Clock::now() < next_attempt) continue;
      if (queue_.empty() && spilled_) refill_locked();
      if (queue_.empty()) continue;

      const std::size_t count = std::min(queue_.size(), config_.batch_max);
      const std::vector<JournalEntry> batch(queue_.begin(),
                                            queue_.begin() + static_cast<std::ptrdiff_t>(count));
      lock.unlock();
      const Clock::time_point began = Clock::now();
      std::vector<store_detail::BatchOutcome> outcomes;
      try {
        outcomes = durable_.apply_batch(batch);
      } catch (const std::exception& e) {
        outcomes = {{store_detail::BatchOutcome::Kind::Unavailable, e.what()}};
      }
      const Clock::duration took = Clock::now() - began;
      lock.lock();
      std::size_t taken = 0;
      for (std::size_t i = 0; i < outcomes.size() && i < batch.size(); ++i) {
        const JournalEntry& entry = batch[i];
        const store_detail::BatchOutcome& outcome = outcomes[i];
        if (outcome.kind == store_detail::BatchOutcome::Kind::Unavailable) {
          ++stats_.retries;
          if (stats_.durable_up) {
            log_->error("event=store_unavailable op={} seq={} pending={} error=\"{}\"",
                        store_detail::to_string(entry.op), entry.seq, pending_,
                        printable(outcome.error));
          }
          stats_.durable_up = false;
          next_attempt = Clock::now() + backoff;
          backoff = std::min(backoff * 2, config_.retry_max);
          break;
        }
        if (!stats_.durable_up) {
          log_->info("event=store_available pending={}", pending_);
          stats_.durable_up = true;
        }
        backoff = config_.retry_min;
        if (outcome.kind == store_detail::BatchOutcome::Kind::Refused) {
          ++stats_.failed;
          log_->error("event=store_refused op={} seq={} task={} error=\"{}\"",
                      store_detail::to_string(entry.op), entry.seq,
                      printable(store_detail::task_of(entry)), printable(outcome.error));
          std::ofstream(rejected_path_, std::ios::app) << store_detail::encode(entry) << '\n';
        } else {
          ++stats_.written;
          ++taken;
        }
        queue_.pop_front();
        written_seq_ = entry.seq;
        --pending_;
        ++since_saved_;
      }
      if (observer_ && taken > 0) {
        // The entries of one batch share its round trip: each is given its share.
        const auto each = std::chrono::duration<double>(took) / static_cast<double>(taken);
        for (std::size_t i = 0; i < taken; ++i) observer_(each);
      }
      if (pending_ == 0) {
        spilled_ = false;  // every entry journaled is written: the memory queue serves again
        // The mark of what was written is saved without the lock, so that the engine's
        // appends never wait for the file system's metadata (a rename, under fdatasync's
        // journal commits, took up to 0.8 ms), and at most once a second (at every drain it
        // took an eighth of the service's CPU at 3,000 robots): a kill replays at most the
        // last second's written entries, harmlessly. The journal itself is emptied only
        // past compact_bytes, with the lock (no append may come between), the mark first.
        const bool empty = journal_bytes_ >= config_.compact_bytes && journal_bytes_ > 0;
        const Clock::time_point now = Clock::now();
        if (written_seq_ != saved_mark_ && (empty || now - saved_at_ >= kMarkInterval)) {
          const std::uint64_t mark = written_seq_;
          since_saved_ = 0;
          lock.unlock();
          save_written(mark);
          lock.lock();
        }
        if (empty && pending_ == 0 && written_seq_ == saved_mark_) empty_journal_locked();
        forget_locked();
        if (pending_ == 0) drained_.notify_all();  // flush(): written, and the mark saved
      } else if (since_saved_ >= 256) {
        save_written_locked();
        // Under a load that never lets the queue run dry: keep the journal and the copy
        // bounded all the same.
        if (journal_bytes_ > config_.rewrite_bytes && !spilled_) rewrite_locked();
        if (++saves_ % 16 == 0) forget_locked();
      }
    }
  }

  void refill_locked() {
    queue_ = std::deque<JournalEntry>();
    std::vector<JournalEntry> more = read_journal(written_seq_, config_.max_queued);
    for (JournalEntry& e : more) queue_.push_back(std::move(e));
    spilled_ = queue_.size() < pending_;
  }

  void save_written_locked() {
    since_saved_ = 0;
    save_written(written_seq_);
  }

  // The mark of the last entry the durable store took (only the writer thread writes it):
  // a file beside the journal, replaced whole.
  void save_written(std::uint64_t mark) {
    saved_at_ = std::chrono::steady_clock::now();
    const std::string temp = applied_path_ + ".tmp";
    const std::string text = std::to_string(mark) + '\n';
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
    const bool written =
        fd >= 0 && ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    if (fd >= 0) ::close(fd);
    if (!written || ::rename(temp.c_str(), applied_path_.c_str()) != 0) {
      log_->error("event=journal_failed op=save_written error=\"{}\"", errno_text());
      return;
    }
    saved_mark_ = mark;
  }

  // Everything is in the durable store and the mark says so: the journal starts over (the
  // mark first, so that a kill in between only replays what was written already, harmlessly).
  void empty_journal_locked() {
    if (::ftruncate(journal_fd_, 0) != 0) {
      log_->error("event=journal_failed op=truncate error=\"{}\"", errno_text());
    }
    journal_bytes_ = 0;
    spilled_ = false;
  }

  void forget_locked() { copy_.forget_ended(config_.remembered_tasks); }

  // The journal rewritten with only the entries not written yet (all in the memory queue):
  // a new file beside it, synced, then renamed over it.
  void rewrite_locked() {
    save_written_locked();
    const std::string temp = journal_path_ + ".tmp";
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
    if (fd < 0) {
      log_->error("event=journal_failed op=rewrite error=\"{}\"", errno_text());
      return;
    }
    std::string text;
    for (const JournalEntry& e : queue_) text += store_detail::encode(e) + '\n';
    const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                    ::fdatasync(fd) == 0;
    ::close(fd);
    if (!ok || ::rename(temp.c_str(), journal_path_.c_str()) != 0) {
      log_->error("event=journal_failed op=rewrite error=\"{}\"", errno_text());
      ::unlink(temp.c_str());
      return;
    }
    const int fresh = ::open(journal_path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fresh < 0) {
      log_->error("event=journal_failed op=reopen error=\"{}\"", errno_text());
      return;
    }
    ::close(journal_fd_);
    journal_fd_ = fresh;
    journal_bytes_ = text.size();
    ++stats_.rewrites;
  }

  HistoryStore& durable_;
  MatchingRule rule_;
  WriteBehindConfig config_;
  std::shared_ptr<spdlog::logger> log_;
  MemoryHistoryStore copy_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable drained_;
  std::deque<JournalEntry> queue_;
  std::map<std::string, EnvironmentSummary> figures_;
  WriteBehindStats stats_;
  std::function<void(std::chrono::duration<double>)> observer_;  ///< guarded by mutex_
  std::uint64_t last_seq_ = 0;     ///< of the last entry journaled
  std::uint64_t written_seq_ = 0;  ///< of the last entry the durable store took
  std::uint64_t pending_ = 0;      ///< journaled, not written
  std::uint64_t journal_bytes_ = 0;  ///< size of the journal file
  std::uint64_t since_saved_ = 0;    ///< entries taken since the "written" mark was saved
  std::uint64_t saved_mark_ = 0;     ///< the "written" mark last saved
  std::chrono::steady_clock::time_point saved_at_{};  ///< when it was saved
  static constexpr std::chrono::seconds kMarkInterval{1};  ///< most one save a second when drained
  std::uint64_t saves_ = 0;          ///< marks saved while entries were pending
  bool spilled_ = false;           ///< some pending entries are only in the journal
  bool dirty_ = false;             ///< appended since the last fdatasync
  bool stop_ = false;
  int journal_fd_ = -1;
  int lock_fd_ = -1;
  std::string journal_path_, applied_path_, rejected_path_;
  std::thread writer_;
};

WriteBehindStore::WriteBehindStore(HistoryStore& durable, const MatchingRule& rule,
                                   WriteBehindConfig config,
                                   std::shared_ptr<spdlog::logger> logger)
    : impl_(std::make_unique<Impl>(durable, rule, std::move(config), std::move(logger))) {}

WriteBehindStore::WriteBehindStore(std::unique_ptr<HistoryStore> durable, const MatchingRule& rule,
                                   WriteBehindConfig config,
                                   std::shared_ptr<spdlog::logger> logger)
    : owned_(std::move(durable)),
      impl_(std::make_unique<Impl>(*owned_, rule, std::move(config), std::move(logger))) {}

WriteBehindStore::~WriteBehindStore() = default;

bool WriteBehindStore::flush(std::chrono::milliseconds timeout) { return impl_->flush(timeout); }

WriteBehindStats WriteBehindStore::stats() const { return impl_->stats(); }

void WriteBehindStore::set_write_observer(
    std::function<void(std::chrono::duration<double>)> observer) {
  impl_->set_write_observer(std::move(observer));
}

void WriteBehindStore::put_environment(const Environment& environment) {
  JournalEntry e;
  e.op = JournalOp::PutEnvironment;
  e.environment = environment;
  impl_->write(std::move(e));
}

std::optional<Environment> WriteBehindStore::environment(const std::string& id) {
  return impl_->copy().environment(id);
}

void WriteBehindStore::set_route_capacity(const RouteKey& route, const MatchingRule& rule,
                                          std::optional<std::int64_t> capacity) {
  JournalEntry e;
  e.op = JournalOp::SetRouteCapacity;
  e.route = route;
  e.rule = rule;
  e.capacity = capacity;
  impl_->write(std::move(e));
}

std::optional<RouteStatistics> WriteBehindStore::route_statistics(const RouteKey& route,
                                                                  const MatchingRule& rule) {
  return impl_->copy().route_statistics(route, rule);
}

std::vector<HistoryRecord> WriteBehindStore::route_records(const RouteKey& route,
                                                           const MatchingRule& rule) {
  return impl_->copy().route_records(route, rule);
}

std::int64_t WriteBehindStore::history_size(const std::string& environment) {
  return impl_->copy().history_size(environment);
}

std::vector<RouteSummary> WriteBehindStore::routes(const std::string& environment) {
  return impl_->copy().routes(environment);
}

std::vector<AuxiliaryRecord> WriteBehindStore::auxiliary_records(
    const RouteKey& route, const MatchingRule& rule, const AuxiliaryCriterion& criterion) {
  return impl_->copy().auxiliary_records(route, rule, criterion);
}

bool WriteBehindStore::add_history(const HistoryRecord& record, const MatchingRule& rule) {
  JournalEntry e;
  e.op = JournalOp::AddHistory;
  e.history = record;
  e.rule = rule;
  return impl_->write(std::move(e));
}

bool WriteBehindStore::add_auxiliary(const AuxiliaryRecord& record, const MatchingRule& rule) {
  JournalEntry e;
  e.op = JournalOp::AddAuxiliary;
  e.auxiliary = record;
  e.rule = rule;
  return impl_->write(std::move(e));
}

std::int64_t WriteBehindStore::apply_auxiliary_retention(const AuxiliaryRetention& retention) {
  JournalEntry e;
  e.op = JournalOp::AuxiliaryRetention;
  e.retention = retention;
  std::int64_t removed = 0;
  impl_->write(std::move(e), nullptr, &removed);
  return removed;
}

bool WriteBehindStore::start_task(const TaskStarted& started,
                                  const std::optional<HistorySnapshot>& snapshot) {
  JournalEntry e;
  e.op = JournalOp::StartTask;
  e.started = started;
  e.snapshot = snapshot;
  return impl_->write(std::move(e));
}

bool WriteBehindStore::record_goal(const GoalReached& goal, const Prediction& prediction) {
  JournalEntry e;
  e.op = JournalOp::RecordGoal;
  e.goal = goal;
  e.prediction = prediction;
  return impl_->write(std::move(e));
}

bool WriteBehindStore::finish_task(const TaskResult& result, const Bookkeeping& booking,
                                   const MatchingRule& rule) {
  return finish_task_reporting(result, booking, rule).written;
}

FinishReport WriteBehindStore::finish_task_reporting(const TaskResult& result,
                                                     const Bookkeeping& booking,
                                                     const MatchingRule& rule) {
  JournalEntry e;
  e.op = JournalOp::FinishTask;
  e.result = result;
  e.booking = booking;
  e.rule = rule;
  // The copy is the history this store answers from, so its changes are the ones to report.
  FinishReport report;
  report.written = impl_->write(std::move(e), &report);
  return report;
}

bool WriteBehindStore::abandon_task(const std::string& task_id) {
  JournalEntry e;
  e.op = JournalOp::AbandonTask;
  e.task_id = task_id;
  return impl_->write(std::move(e));
}

std::optional<TaskRow> WriteBehindStore::task(const std::string& task_id) {
  return impl_->copy().task(task_id);
}

std::vector<TaskRow> WriteBehindStore::open_tasks() { return impl_->copy().open_tasks(); }

EnvironmentSummary WriteBehindStore::summary(const std::string& environment) {
  store_detail::require_id(environment, "environment");
  return impl_->summary(environment);
}

StoreImage WriteBehindStore::image(std::size_t recent_ended) {
  StoreImage image = impl_->copy().image(recent_ended);
  for (EnvironmentSummary& s : image.summaries) s = impl_->summary(s.environment);
  return image;
}

}  // namespace punctual
