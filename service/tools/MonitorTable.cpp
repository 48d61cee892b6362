#include "MonitorTable.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <vector>

#include <punctual/core/Printable.hpp>

namespace punctual {

namespace {

constexpr std::size_t kRecent = 5;

// An id escaped and cut to `width` columns ('~' marks a cut).
std::string cell(const std::string& text, std::size_t width) {
  std::string shown = printable(text);
  if (shown.size() > width) shown = shown.substr(0, width - 1) + "~";
  return shown;
}

std::string seconds(double s) {
  if (!std::isfinite(s)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", s);
  return text;
}

const char* leg_name(Leg leg) {
  switch (leg) {
    case Leg::Outbound: return "out";
    case Leg::AtGoal: return "goal";
    case Leg::Return: return "back";
    case Leg::Done: return "done";
  }
  return "?";
}

}  // namespace

std::string format_rate(std::uint64_t correct, std::uint64_t judged) {
  if (judged == 0) return "n/a";
  char text[64];
  std::snprintf(text, sizeof text, "%llu/%llu = %.1f %%", static_cast<unsigned long long>(correct),
                static_cast<unsigned long long>(judged),
                100.0 * static_cast<double>(correct) / static_cast<double>(judged));
  return text;
}

TaskTable::TaskTable(std::size_t capacity) : capacity_(std::max<std::size_t>(1, capacity)) {}

TaskTable::Row& TaskTable::row(const std::string& task_id, const std::string& robot,
                               const std::string& environment) {
  auto it = tasks_.find(task_id);
  if (it == tasks_.end()) {
    if (tasks_.size() >= capacity_) {
      auto oldest = std::min_element(tasks_.begin(), tasks_.end(), [](const auto& a, const auto& b) {
        return a.second.order < b.second.order;
      });
      tasks_.erase(oldest);
    }
    Row r;
    r.order = next_order_++;
    r.expected_s = std::numeric_limits<double>::quiet_NaN();
    it = tasks_.emplace(task_id, r).first;
  }
  it->second.robot = robot;
  it->second.environment = environment;
  return it->second;
}

void TaskTable::on_task_accepted(const TaskAcceptedMessage& m) {
  Row& r = row(m.task_id, m.robot_id, m.environment);
  r.deadline_s = m.deadline_s;
  if (!r.predicted) r.mode = m.mode;
  if (std::isnan(r.expected_s)) r.expected_s = m.expected_total_s;
}

void TaskTable::on_early_warning(const EarlyWarningMessage& m) {
  Row& r = row(m.task_id, m.robot_id, m.environment);
  r.deadline_s = m.deadline_s;
  r.leg = m.leg;
  r.elapsed_s = std::max(r.elapsed_s, m.elapsed_s);
  r.p_miss = m.miss_probability;
  r.expected_s = m.expected_total_s;
  r.warned = r.warned || m.warning;
}

void TaskTable::on_prediction(const PredictionMessage& m) {
  Row& r = row(m.task_id, m.robot_id, m.environment);
  const Prediction& p = m.prediction;
  r.predicted = true;
  r.mode = p.mode;
  r.verdict = p.verdict;
  r.deadline_s = p.deadline_s;
  if (r.leg == Leg::Outbound) r.leg = Leg::AtGoal;
  r.elapsed_s = std::max(r.elapsed_s, p.cet_s);
  if (std::isfinite(p.estimated_return_s)) r.expected_s = p.cet_s + p.estimated_return_s;
  if (std::isfinite(p.miss_probability) && p.miss_probability >= 0.0) r.p_miss = p.miss_probability;
}

void TaskTable::on_outcome(const OutcomeMessage& m) {
  tasks_.erase(m.task_id);
  ++outcomes_;
  if (m.has_correctness) {
    ++judged_;
    correct_ += m.prediction_correct ? 1 : 0;
  }
  char line[512];
  std::snprintf(line, sizeof line, "%-12s %-16s %-9s TT %7s s vs DL %7s s  %-6s %s",
                cell(m.robot_id, 12).c_str(), cell(m.task_id, 16).c_str(), to_string(m.end),
                seconds(m.total_time_s).c_str(), seconds(m.deadline_s).c_str(),
                m.deadline_met ? "met" : "missed",
                !m.has_correctness ? "not judged" : (m.prediction_correct ? "right" : "WRONG"));
  recent_.emplace_back(line);
  while (recent_.size() > kRecent) recent_.pop_front();
}

void TaskTable::on_summary(const EnvironmentSummary& s) { summaries_[s.environment] = s; }

void TaskTable::render(std::ostream& out, std::size_t max_rows) const {
  std::vector<std::pair<std::string, const Row*>> rows;
  rows.reserve(tasks_.size());
  for (const auto& [id, r] : tasks_) rows.emplace_back(id, &r);
  // Most at risk first: a MISS verdict, then by P(miss), then the oldest.
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
    const Row& x = *a.second;
    const Row& y = *b.second;
    const bool xm = x.verdict == Verdict::Miss, ym = y.verdict == Verdict::Miss;
    if (xm != ym) return xm;
    if (x.p_miss != y.p_miss) return x.p_miss > y.p_miss;
    return x.order < y.order;
  });
  char line[512];
  out << "punctual-monitor: " << tasks_.size() << " tasks in flight, " << outcomes_
      << " outcomes, correct " << format_rate(correct_, judged_) << '\n';
  std::snprintf(line, sizeof line, "%-14s %-12s %-16s %-4s %8s %8s %9s %6s  %s\n", "ENVIRONMENT",
                "ROBOT", "TASK", "LEG", "ELAPSED", "DL", "EXPECTED", "P(MISS)", "VERDICT");
  out << line;
  std::size_t shown = 0;
  for (const auto& [id, r] : rows) {
    if (shown == max_rows) break;
    ++shown;
    char p[16] = "-";
    if (r->p_miss >= 0.0) std::snprintf(p, sizeof p, "%.2f", r->p_miss);
    std::string verdict = !r->predicted ? "-"
                          : r->mode == Mode::Learning ? "LEARNING"
                          : r->verdict == Verdict::Miss ? "MISS"
                                                        : "MEET";
    if (r->warned) verdict += " (warned)";
    std::snprintf(line, sizeof line, "%-14s %-12s %-16s %-4s %8s %8s %9s %6s  %s\n",
                  cell(r->environment, 14).c_str(), cell(r->robot, 12).c_str(),
                  cell(id, 16).c_str(), leg_name(r->leg), seconds(r->elapsed_s).c_str(),
                  seconds(r->deadline_s).c_str(), seconds(r->expected_s).c_str(), p,
                  verdict.c_str());
    out << line;
  }
  if (rows.size() > shown) out << "... and " << rows.size() - shown << " more\n";
  if (rows.empty()) out << "(no task in flight)\n";
  out << "\nlatest outcomes:\n";
  if (recent_.empty()) out << "  (none yet)\n";
  for (auto it = recent_.rbegin(); it != recent_.rend(); ++it) out << "  " << *it << '\n';
  if (!summaries_.empty()) out << "\nenvironments:\n";
  for (const auto& [env, s] : summaries_) {
    std::snprintf(line, sizeof line,
                  "  %-14s started %llu finished %llu correct %s rejected %llu abandoned %llu\n",
                  cell(env, 14).c_str(), static_cast<unsigned long long>(s.tasks_started),
                  static_cast<unsigned long long>(s.tasks_finished),
                  format_rate(s.correct, s.judged).c_str(),
                  static_cast<unsigned long long>(s.rejected_messages),
                  static_cast<unsigned long long>(s.abandoned));
    out << line;
  }
}

}  // namespace punctual
