#include "Monitor.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

#include <punctual/core/Printable.hpp>

#include "MonitorTable.hpp"
#include "Terms.hpp"

namespace punctual {

MonitorPrinter::MonitorPrinter(std::ostream& out) : out_(out) {}

void MonitorPrinter::on_prediction(const PredictionMessage& m) {
  const Prediction& p = m.prediction;
  auto term = [](double v) { return format_term(v, "%.1f"); };
  // The formula's terms, each "n/a" when not known (LEARNING with no history).
  const std::string terms = "(DL " + term(p.deadline_s) + " - CET " + term(p.cet_s) +
                            ") - (TAT " + term(p.tat_s) + " - PAT " + term(p.pat_s) +
                            " + TAFO " + term(p.tafo_s) + " + TMO " + term(p.tmo_s) + ")";
  const std::string slack = format_term(p.slack_s, "%+7.2f", 7);
  char line[2048];  // ids are escaped: up to 4 bytes each
  if (p.mode == Mode::Learning) {
    std::snprintf(line, sizeof line,
                  "predict %-10s %-14s LEARNING   %zu of %zu records  slack %s s = %s%s\n",
                  printable(m.robot_id).c_str(), printable(m.task_id).c_str(), p.history_count,
                  p.min_history,
                  slack.c_str(), terms.c_str(), p.criterion == CriterionKind::None ? "" : " [aux]");
  } else {
    std::snprintf(line, sizeof line, "predict %-10s %-14s %-10s slack %s s = %s%s  n=%zu\n",
                  printable(m.robot_id).c_str(), printable(m.task_id).c_str(),
                  p.verdict == Verdict::Miss ? "MISS" : "MEET", slack.c_str(), terms.c_str(),
                  p.criterion == CriterionKind::None ? "" : " [aux]", p.history_count);
  }
  out_ << line << std::flush;
}

void MonitorPrinter::on_outcome(const OutcomeMessage& m) {
  ++outcomes_;
  if (m.has_correctness) {
    ++judged_;
    correct_ += m.prediction_correct ? 1 : 0;
  }
  char line[2048];  // ids are escaped: up to 4 bytes each
  std::snprintf(line, sizeof line,
                "outcome %-10s %-14s %-9s TT %6.1f s vs DL %6.1f s: %-6s %s   running %s\n",
                printable(m.robot_id).c_str(), printable(m.task_id).c_str(), to_string(m.end),
                m.total_time_s, m.deadline_s,
                m.deadline_met ? "met" : "missed",
                !m.has_correctness ? "(not judged)" : (m.prediction_correct ? "right" : "WRONG"),
                format_rate(correct_, judged_).c_str());
  out_ << line << std::flush;
}

void MonitorPrinter::on_early_warning(const EarlyWarningMessage& m) {
  if (!m.warning) return;
  char line[2048];  // ids are escaped: up to 4 bytes each
  std::snprintf(line, sizeof line,
                "warning %-10s %-14s P(miss) %.2f at %.1f s on the %s leg: expected TT %.1f s "
                "(sd %.1f) vs DL %.1f s\n",
                printable(m.robot_id).c_str(), printable(m.task_id).c_str(), m.miss_probability,
                m.elapsed_s,
                to_string(m.leg), m.expected_total_s, m.sigma_s, m.deadline_s);
  out_ << line << std::flush;
}

void MonitorPrinter::on_task_accepted(const TaskAcceptedMessage& m) {
  // A route with no record has no PAT, TAT or expected total (NaN on the wire).
  auto time = [](double s) {
    if (!std::isfinite(s)) return std::string("   -  ");
    char text[32];
    std::snprintf(text, sizeof text, "%6.1f", s);
    return std::string(text);
  };
  char line[2048];  // ids are escaped: up to 4 bytes each
  std::snprintf(line, sizeof line,
                "accept  %-10s %-14s %-10s %zu of %zu records  PAT %s  TAT %s  expected TT %s s "
                "vs DL %.1f s%s\n",
                printable(m.robot_id).c_str(), printable(m.task_id).c_str(),
                m.mode == Mode::Learning ? "LEARNING" : "PREDICTION", m.history_count,
                m.min_history, time(m.pat_s).c_str(), time(m.tat_s).c_str(),
                time(m.expected_total_s).c_str(), m.deadline_s,
                m.criterion == CriterionKind::None ? "" : " [aux]");
  out_ << line << std::flush;
}

void MonitorPrinter::on_summary(const EnvironmentSummary& s) {
  char line[2048];  // ids are escaped: up to 4 bytes each
  std::snprintf(line, sizeof line,
                "summary %-12s started %llu finished %llu predictions %llu learning %llu correct "
                "%s rejected %llu abandoned %llu\n",
                printable(s.environment).c_str(), static_cast<unsigned long long>(s.tasks_started),
                static_cast<unsigned long long>(s.tasks_finished),
                static_cast<unsigned long long>(s.predictions),
                static_cast<unsigned long long>(s.learning),
                format_rate(s.correct, s.judged).c_str(),
                static_cast<unsigned long long>(s.rejected_messages),
                static_cast<unsigned long long>(s.abandoned));
  out_ << line << std::flush;
}

}  // namespace punctual
