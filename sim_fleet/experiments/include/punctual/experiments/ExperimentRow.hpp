#pragma once
/// One row of the experiments' task table: a task of one experiment with everything the
/// predictors said about it and what happened. Written to and read from CSV (no quoting:
/// no field contains a comma).

#include <iosfwd>
#include <string>
#include <vector>

namespace punctual::experiments {

/// Verdict of a predictor for one task: "meet", "miss", or "" when it gave none.
using VerdictText = std::string;

/// Every task of every experiment.
struct ExperimentRow {
  std::string experiment;   ///< "static", "corridor", "aux-return", "warehouse"
  std::string config;       ///< scenario name (paper_c1, corridor, ...)
  std::string size;         ///< history capacity, records
  std::string phase;        ///< "learning", or the prediction phase the task belongs to
  int trial = 0;            ///< index of the task within its run, from 0
  std::string task_id;
  std::string robot;
  std::string home;
  std::string goal;
  double start_tod_s = 0.0; ///< local time of day at the start, seconds
  double activity = 1.0;    ///< activity factor of the scenario at the start
  double dl_s = 0.0;        ///< DL, seconds from the start
  int history = 0;          ///< matching main-history records at the goal
  double pat_s = 0.0;       ///< PAT at the goal, seconds
  double tat_s = 0.0;       ///< TAT at the goal, seconds
  double cet_s = 0.0;       ///< CET at the goal, seconds
  double pt_s = 0.0;        ///< PT, seconds
  double tt_s = 0.0;        ///< TT, seconds
  std::string end;          ///< completed / aborted / cancelled
  int fixed_out = 0;        ///< fixed unknown obstacles met on the way out
  int moving_out = 0;       ///< moving unknown obstacles met on the way out
  int fixed_ret = 0;        ///< fixed unknown obstacles met at the goal or on the way back
  int moving_ret = 0;       ///< moving unknown obstacles met at the goal or on the way back
  VerdictText paper;        ///< the engine's published verdict (the paper's formula)
  VerdictText off;          ///< core predict(), auxiliary mechanism off
  VerdictText latest5;      ///< core predict() with the latest-5 auxiliary correction
  VerdictText all;          ///< core predict() with the all-records auxiliary correction
  VerdictText window;       ///< core predict() with the time-window auxiliary correction
  VerdictText autoaux;      ///< the automatic auxiliary mechanism's verdict
  std::string auto_choice;  ///< criterion the automatic mechanism used ("none" = off)
  double p_miss = -1.0;     ///< P(miss) at the goal (core miss_probability_at_goal); -1: none
  VerdictText pmiss;        ///< P(miss) >= risk level
  /// P(miss) at the goal with the outbound velocity (ProbabilityConfig::condition_on_velocity).
  double p_miss_v = -1.0;
  VerdictText pmissv;       ///< p_miss_v >= risk level
  /// The formula (no auxiliary mechanism) over the robot's own records of the route (history
  /// keyed by robot as well as route), once the robot has 10 of them.
  VerdictText perrobot;
  double p_start = -1.0;    ///< early-warning P(miss) at the first progress report; -1: none
  double p_mid = -1.0;      ///< early-warning P(miss) half way to the goal; -1: none
  VerdictText early;        ///< early warning raised by the goal (on the way out or at it)
  double warn_s = -1.0;     ///< elapsed time of the first early warning, seconds; -1: none
  VerdictText limit;        ///< majority verdict of the re-simulated return legs
  double limit_p = -1.0;    ///< share of re-simulated return legs that missed; -1: none
  int limit_n = 0;          ///< re-simulated return legs
  std::string engine_correct;  ///< the engine's own judgement of its verdict: "1", "0", ""
  std::string missed;       ///< outcome: "1" missed, "0" met, "" not judged (not completed)
};

/// Names of the predictor columns, in CSV order.
const std::vector<std::string>& predictor_columns();
/// The verdict of predictor column `name` of `row`; throws std::invalid_argument for an
/// unknown name.
const VerdictText& verdict_of(const ExperimentRow& row, const std::string& name);

/// Column names of the CSV, in order.
const std::vector<std::string>& csv_columns();
/// Writes the header line.
void write_csv_header(std::ostream& out);
/// Writes one row.
void write_csv_row(std::ostream& out, const ExperimentRow& row);
/// Parses a CSV written by write_csv_header / write_csv_row. Throws std::invalid_argument
/// naming the line on a malformed file.
std::vector<ExperimentRow> read_csv(std::istream& in);

}  // namespace punctual::experiments
