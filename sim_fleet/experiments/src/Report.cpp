#include <punctual/experiments/Report.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <punctual/core/Evaluation.hpp>
#include <punctual/sim/Random.hpp>

namespace punctual::experiments {
namespace {

namespace fs = std::filesystem;

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string pct(double share) { return fixed(100.0 * share, 1) + " %"; }

std::string interval_text(const RateInterval& r) {
  return "[" + fixed(100.0 * r.low, 1) + ", " + fixed(100.0 * r.high, 1) + "]";
}

std::vector<std::string> split_plus(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == '+') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

bool judged_row(const ExperimentRow& r, const std::string& predictor) {
  return !verdict_of(r, predictor).empty() && !r.missed.empty();
}

/// The probability behind a probabilistic predictor's verdict (-1: none).
double probability_of(const ExperimentRow& r, const std::string& predictor) {
  if (predictor == "pmiss") return r.p_miss;
  if (predictor == "pmissv") return r.p_miss_v;
  if (predictor == "early") return r.p_mid;
  if (predictor == "limit") return r.limit_p;
  return -1.0;
}

bool probabilistic(const std::string& predictor) {
  return predictor == "pmiss" || predictor == "pmissv" || predictor == "early" || predictor == "limit";
}

/// Seconds between the decision and the deadline for a miss caught by `predictor`.
std::optional<double> lead_of(const ExperimentRow& r, const std::string& predictor) {
  if (r.missed != "1" || verdict_of(r, predictor) != "miss") return std::nullopt;
  const double decided = predictor == "early" ? r.warn_s : r.cet_s;
  if (decided < 0.0) return std::nullopt;
  return r.dl_s - decided;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Metrics {
  Confusion confusion;
  std::optional<double> brier;
  std::vector<double> leads;
};

Metrics metrics_of(const std::vector<ExperimentRow>& rows, const std::string& experiment,
                   const std::string& config, const std::string& size, const std::string& subset,
                   const std::string& predictor) {
  Metrics m;
  std::vector<double> p;
  std::vector<bool> missed;
  for (const ExperimentRow& r : rows) {
    if (!selects(r, experiment, config, size, subset) || !judged_row(r, predictor)) continue;
    m.confusion.add(verdict_of(r, predictor) == "miss", r.missed == "1");
    if (auto lead = lead_of(r, predictor)) m.leads.push_back(*lead);
    const double prob = probability_of(r, predictor);
    if (prob >= 0.0) {
      p.push_back(prob);
      missed.push_back(r.missed == "1");
    }
  }
  if (probabilistic(predictor) && !p.empty()) m.brier = score_probabilities(p, missed).brier;
  return m;
}

/// One row of a rate table: what is selected and the paper's figure (may be empty).
struct Selection {
  std::string experiment;
  std::string config;
  std::string size;
  std::string subset;
  std::string predictor;
  std::string paper;
};

const char* kRateHeader =
    "| experiment | config | size | subset | predictor | judged | correct | rate | 95 % CI | TP | FP | TN | FN "
    "| precision (miss) | recall (miss) | Brier | median lead s | of limit | paper |";

void write_rate_table(std::ostream& out, const std::vector<ExperimentRow>& rows,
                      const std::vector<Selection>& selections) {
  out << kRateHeader << "\n";
  out << "|---|---|---|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const Selection& s : selections) {
    const Metrics m = metrics_of(rows, s.experiment, s.config, s.size, s.subset, s.predictor);
    const Confusion& c = m.confusion;
    if (s.predictor == "limit" && c.total() == 0) continue;  // no re-simulation in that run
    const RateCell limit = rate_of(rows, s.experiment, s.config, s.size, s.subset, "limit");
    std::string of_limit = "—";
    if (limit.judged > 0 && limit.correct > 0 && c.total() > 0) {
      const double own = static_cast<double>(c.correct()) / static_cast<double>(c.total());
      const double best = static_cast<double>(limit.correct) / static_cast<double>(limit.judged);
      of_limit = fixed(100.0 * own / best, 0) + " %";
    }
    out << "| " << s.experiment << " | " << s.config << " | " << s.size << " | " << s.subset << " | "
        << s.predictor << " | " << c.total() << " | " << c.correct() << " | "
        << format_rate(c.correct(), c.total()) << " | "
        << (c.total() > 0 ? interval_text(c.correct_rate()) : "—") << " | " << c.true_miss << " | "
        << c.false_miss << " | " << c.true_meet << " | " << c.false_meet << " | "
        << (c.true_miss + c.false_miss > 0 ? fixed(c.precision_miss(), 2) : "—") << " | "
        << (c.true_miss + c.false_meet > 0 ? fixed(c.recall_miss(), 2) : "—") << " | "
        << (m.brier ? fixed(*m.brier, 3) : "—") << " | "
        << (m.leads.empty() ? "—" : fixed(median(m.leads), 1)) << " | " << of_limit << " | "
        << (s.paper.empty() ? "—" : s.paper) << " |\n";
  }
  out << "\n";
}

/// Distinct values of a column over the rows of an experiment, in first-seen order.
std::vector<std::string> distinct(const std::vector<ExperimentRow>& rows, const std::string& experiment,
                                  std::string ExperimentRow::*member) {
  std::vector<std::string> out;
  for (const ExperimentRow& r : rows) {
    if (r.experiment != experiment) continue;
    if (std::find(out.begin(), out.end(), r.*member) == out.end()) out.push_back(r.*member);
  }
  return out;
}

std::vector<std::string> static_sizes(const std::vector<ExperimentRow>& rows) {
  std::vector<std::string> sizes = distinct(rows, "static", &ExperimentRow::size);
  std::sort(sizes.begin(), sizes.end(), [](const std::string& a, const std::string& b) { return std::stol(a) < std::stol(b); });
  return sizes;
}

std::string paper_static(const std::string& size) {
  if (size == "50") return "52–62 %";
  if (size == "200") return "72–77 %";
  if (size == "600") return "84–87 %";
  if (size == "1000") return "> 90 %";
  return "";
}

double paper_static_mid(const std::string& size) {
  if (size == "50") return 57.0;
  if (size == "200") return 74.5;
  if (size == "600") return 85.5;
  if (size == "1000") return 90.0;
  return -1.0;
}

struct MinMeanMax {
  double min = 0.0, mean = 0.0, max = 0.0;
  std::size_t n = 0;
};

MinMeanMax min_mean_max(const std::vector<double>& v) {
  MinMeanMax m;
  if (v.empty()) return m;
  m.n = v.size();
  m.min = *std::min_element(v.begin(), v.end());
  m.max = *std::max_element(v.begin(), v.end());
  double s = 0.0;
  for (double x : v) s += x;
  m.mean = s / static_cast<double>(v.size());
  return m;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n < 3) return std::nan("");
  double ma = 0.0, mb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : std::nan("");
}

double stddev(const std::vector<double>& v) {
  if (v.size() < 2) return std::nan("");
  const MinMeanMax m = min_mean_max(v);
  double s = 0.0;
  for (double x : v) s += (x - m.mean) * (x - m.mean);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

/// What the paper's climb with history size would need, measured on our calibrated runs:
/// the formula (DL = TAT, no obstacle: MEET iff PT ≤ PAT; met iff TT ≤ TAT) on histories
/// resampled from each room's own clean tasks at the largest size, with every record's
/// deviation from the room's mean scaled by k (k = 1: the runs as simulated).
void write_climb(std::ostream& md, const std::vector<ExperimentRow>& rows, const std::vector<std::string>& configs,
                 const std::vector<std::string>& sizes, std::uint64_t seed) {
  if (sizes.empty()) return;
  const std::string top = sizes.back();
  // Scale factors: the whole record (PT and TT alike), then the return leg only (TT − PT).
  const std::vector<double> ks = {1.0, 4.0, 16.0, 4.0, 16.0, 64.0};
  const std::size_t kReturnOnly = 3;  // rows from here scale the return leg only
  constexpr int kTrials = 1500;
  sim::Rng rng(sim::mix_seed(seed, sim::hash_name("climb")));
  // rate[k][size] pooled over the rooms
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> hits(ks.size(), std::vector<std::pair<std::size_t, std::size_t>>(sizes.size()));
  std::size_t pooled = 0;
  for (const std::string& c : configs) {
    std::vector<double> pt, tt;
    for (const ExperimentRow& r : rows) {
      if (r.experiment == "static-cal" && r.config == c && r.size == top && r.end == "completed" &&
          r.fixed_out + r.fixed_ret + r.moving_out + r.moving_ret == 0) {
        pt.push_back(r.pt_s);
        tt.push_back(r.tt_s);
      }
    }
    if (pt.size() < 3) continue;
    pooled += pt.size();
    const double mpt = min_mean_max(pt).mean, mtt = min_mean_max(tt).mean;
    for (std::size_t ki = 0; ki < ks.size(); ++ki) {
      for (std::size_t si = 0; si < sizes.size(); ++si) {
        const std::size_t n = static_cast<std::size_t>(std::stol(sizes[si]));
        for (int t = 0; t < kTrials; ++t) {
          const std::size_t j = rng.index(pt.size());
          double spt = 0.0, stt = 0.0;
          for (std::size_t i = 0; i < n; ++i) {
            std::size_t o = rng.index(pt.size() - 1);
            if (o >= j) ++o;  // never the task itself
            if (ki < kReturnOnly) {
              spt += mpt + ks[ki] * (pt[o] - mpt);
              stt += mtt + ks[ki] * (tt[o] - mtt);
            } else {
              spt += pt[o];
              stt += pt[o] + (mtt - mpt) + ks[ki] * ((tt[o] - pt[o]) - (mtt - mpt));
            }
          }
          const bool meet_said = pt[j] <= spt / static_cast<double>(n);
          const bool met = tt[j] <= stt / static_cast<double>(n);
          ++hits[ki][si].first;
          if (meet_said == met) ++hits[ki][si].second;
        }
      }
    }
  }
  if (pooled == 0) return;
  md << "#### What the climb with history size would need\n\n"
     << "Measured on the calibrated runs themselves: the formula with DL = TAT on histories resampled from each room's "
        "own " << pooled << " clean tasks at size " << top << " (a random task, and n other tasks as its history), with "
        "every history record's deviation from the room's mean multiplied by k (whole record: PT and TT; return leg "
        "only: TT − PT). k = 1 is the robot as simulated (it should give the rates above); a larger k stands for "
        "history records that spread more than the runs being predicted. " << kTrials << " draws per room, size and k, pooled over C1–C3.\n\n";
  md << "| history records' spread |";
  for (const std::string& sz : sizes) md << " " << sz << " |";
  md << " rise from " << sizes.front() << " to " << top << " |\n|---|";
  for (std::size_t i = 0; i <= sizes.size(); ++i) md << "---:|";
  md << "\n";
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t ki = 0; ki < ks.size(); ++ki) {
    md << "| " << (ki < kReturnOnly ? "whole record" : "return leg only") << ", k = " << fixed(ks[ki], 0) << " |";
    double d = 0.0;
    bool any = false;
    for (std::size_t si = 0; si < sizes.size(); ++si) {
      const auto [n, ok] = hits[ki][si];
      const double r = static_cast<double>(ok) / static_cast<double>(n);
      md << " " << pct(r) << " |";
      if (paper_static_mid(sizes[si]) >= 0.0) {
        d += std::pow(100.0 * r - paper_static_mid(sizes[si]), 2);
        any = true;
      }
    }
    const double first = static_cast<double>(hits[ki].front().second) / static_cast<double>(hits[ki].front().first);
    const double last = static_cast<double>(hits[ki].back().second) / static_cast<double>(hits[ki].back().first);
    md << " " << (last >= first ? "+" : "") << fixed(100.0 * (last - first), 1) << " points |\n";
    if (any && d < best_d) {
      best_d = d;
      best = ki;
    }
  }
  md << "| paper (C1–C3) |";
  for (const std::string& sz : sizes) md << " " << (paper_static(sz).empty() ? "—" : paper_static(sz)) << " |";
  md << " about +33 points |\n\n";
  const double rise_whole = static_cast<double>(hits[kReturnOnly - 1].back().second) / static_cast<double>(hits[kReturnOnly - 1].back().first) -
                            static_cast<double>(hits[kReturnOnly - 1].front().second) / static_cast<double>(hits[kReturnOnly - 1].front().first);
  md << "Closest to the paper's curve (midpoints of its ranges): " << (best < kReturnOnly ? "whole record" : "return leg only")
     << ", k = " << fixed(ks[best], 0) << ". Noisier records as a whole do not make the rate climb (at k = "
     << fixed(ks[kReturnOnly - 1], 0) << " the rise is " << fixed(100.0 * rise_whole, 1)
     << " points): an error in PAT comes with the same error in TAT (the same records), and the verdict compares PT "
        "with PAT as the outcome compares TT with TAT, so a shared error moves both thresholds together. What the "
        "climb needs, measured here, is an error of TAT that PAT does not share and that shrinks with the history "
        "size: history records whose return legs spread much more than those of the runs being predicted (the rows "
        "\"return leg only\"), while the runs being predicted keep TT's spread close to PT's as Table III says. "
        "Neither preset has that: every record of a route is drawn like the task being predicted.\n\n";
}

// ---- plots ------------------------------------------------------------------------------

bool have_gnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

void run_gnuplot(const fs::path& dir, const std::string& name, const std::string& script, std::ostream& log) {
  const fs::path gp = dir / "plots" / (name + ".gp");
  {
    std::ofstream f(gp);
    f << "set terminal pngcairo noenhanced size 900,540 font 'sans,11'\n"
      << "set output '" << (dir / (name + ".png")).string() << "'\n"
      << script;
  }
  const fs::path png = dir / (name + ".png");
  std::error_code ec;
  fs::remove(png, ec);  // never leave the picture of an earlier run beside this report
  const std::string cmd = "gnuplot '" + gp.string() + "' 2>'" + (dir / "plots" / (name + ".log")).string() + "'";
  const bool ok = std::system(cmd.c_str()) == 0;
  if (fs::exists(png, ec) && fs::file_size(png, ec) == 0) fs::remove(png, ec);  // no empty pictures
  if (!ok) log << "report: gnuplot failed for " << name << " (see plots/" << name << ".log)\n";
}

/// Removes a picture this report does not draw (left by an earlier run in the folder).
void remove_picture(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  fs::remove(dir / (name + ".png"), ec);
}

/// The markdown of a picture, or a note that it was not drawn (no run of its experiment).
std::string picture(bool drawn, const std::string& alt, const std::string& file) {
  if (drawn) return "![" + alt + "](" + file + ")\n\n";
  return "(" + file + " not drawn: this report has no run of its experiment)\n\n";
}

/// Grouped bars with 95 % intervals: one group per `groups` entry, one bar per `series`.
/// `cell(group, series)` gives the RateCell.
template <typename Cell>
void bar_plot(const fs::path& dir, const std::string& name, const std::string& title,
              const std::vector<std::string>& groups, const std::vector<std::string>& series,
              const std::vector<std::string>& series_titles, Cell cell, std::ostream& log,
              const std::string& extra = "") {
  const fs::path dat = dir / "plots" / (name + ".dat");
  {
    std::ofstream f(dat);
    f << "# group";
    for (const std::string& s : series) f << " " << s << " low high";
    f << "\n";
    for (const std::string& g : groups) {
      f << '"' << g << '"';
      for (const std::string& s : series) {
        const RateCell c = cell(g, s);
        if (c.judged == 0) {
          f << " NaN NaN NaN";
          continue;
        }
        const RateInterval ri = wilson_interval(c.correct, c.judged);
        f << " " << fixed(100.0 * ri.rate, 2) << " " << fixed(100.0 * ri.low, 2) << " " << fixed(100.0 * ri.high, 2);
      }
      f << "\n";
    }
  }
  std::ostringstream s;
  s << "set title '" << title << "'\nset ylabel 'correct predictions (%)'\nset yrange [0:105]\n"
    << "set grid ytics\nset key outside right top\nset style data histogram\n"
    << "set style histogram errorbars gap 2 lw 1\nset style fill solid 0.7 border -1\nset boxwidth 0.9\n"
    << extra << "plot ";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const std::size_t col = 2 + 3 * i;
    s << (i ? ", " : "") << "'" << dat.string() << "' using " << col << ":" << col + 1 << ":" << col + 2
      << (i == 0 ? ":xtic(1)" : "") << " title '" << series_titles[i] << "'";
  }
  s << "\n";
  run_gnuplot(dir, name, s.str(), log);
}

/// The runs made again over the full stack, against their in-process twins, task for task.
void write_full_stack(std::ostream& md, const std::vector<ExperimentRow>& rows, const RunInfo& info) {
  std::map<std::string, const ExperimentRow*> local;
  for (const ExperimentRow& r : rows) local[r.task_id] = &r;
  std::vector<std::string> experiments;
  for (const ExperimentRow& r : info.full_stack_rows) {
    if (std::find(experiments.begin(), experiments.end(), r.experiment) == experiments.end()) {
      experiments.push_back(r.experiment);
    }
  }
  md << "### Over the full stack\n\n"
     << "The same run again, with the robots' agents publishing over DDS (Fast DDS on loopback) to a "
        "`punctual-service` process with PostgreSQL behind it: there the `paper` verdicts and the outcome "
        "judgements are the ones the service published. The rows are in "
        "[tasks_full_stack.csv](tasks_full_stack.csv). No return legs are re-simulated there (a process with "
        "DDS threads must not fork), so the limit columns are left out of the comparison.\n\n";
  md << "| run | tasks | also in-process | rows identical (every column but the limit) | service predictions | "
        "equal to the in-process engine's | paper, full stack | paper, in-process |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& e : experiments) {
    std::size_t tasks = 0, matched = 0, identical = 0;
    for (const ExperimentRow& r : info.full_stack_rows) {
      if (r.experiment != e) continue;
      ++tasks;
      auto it = local.find(r.task_id);
      if (it == local.end()) continue;
      ++matched;
      if (comparable_fields(r) == comparable_fields(*it->second)) ++identical;
    }
    std::size_t received = 0, agree = 0;
    for (const auto& [job, s] : info.jobs) {
      if (job.full_stack && job.experiment == e) {
        received += s.service_predictions;
        agree += s.service_agree;
      }
    }
    const RateCell full = rate_of(info.full_stack_rows, e, "all", "all", "all", "paper");
    const RateCell mine = rate_of(rows, e, "all", "all", "all", "paper");
    md << "| " << e << " | " << tasks << " | " << matched << " | " << identical << " | " << received << " | " << agree
       << " | " << format_rate(full.correct, full.judged) << " (" << full.correct << "/" << full.judged << ") | "
       << format_rate(mine.correct, mine.judged) << " (" << mine.correct << "/" << mine.judged << ") |\n";
  }
  md << "\n";
}

}  // namespace

bool selects(const ExperimentRow& row, const std::string& experiment, const std::string& config,
             const std::string& size, const std::string& subset) {
  if (row.experiment != experiment) return false;
  if (config != "all" && row.config != config) return false;
  if (size != "all" && row.size != size) return false;
  if (row.phase == "learning") return false;
  if (subset == "all") return true;
  for (const std::string& p : split_plus(subset)) {
    if (row.phase == p) return true;
  }
  return false;
}

RateCell rate_of(const std::vector<ExperimentRow>& rows, const std::string& experiment,
                 const std::string& config, const std::string& size, const std::string& subset,
                 const std::string& predictor) {
  RateCell c;
  for (const ExperimentRow& r : rows) {
    if (!selects(r, experiment, config, size, subset) || !judged_row(r, predictor)) continue;
    ++c.judged;
    if ((verdict_of(r, predictor) == "miss") == (r.missed == "1")) ++c.correct;
  }
  return c;
}

std::string comparable_fields(const ExperimentRow& row) {
  ExperimentRow r = row;
  r.limit.clear();
  r.limit_p = -1.0;
  r.limit_n = 0;
  std::ostringstream line;
  write_csv_row(line, r);
  return line.str();
}

std::string format_rate(std::size_t correct, std::size_t judged) {
  if (judged == 0) return "n/a";
  return pct(static_cast<double>(correct) / static_cast<double>(judged));
}

void write_report(const std::string& dir_name, const std::vector<ExperimentRow>& rows, const RunInfo& info,
                  std::ostream& log) {
  const fs::path dir(dir_name);
  fs::create_directories(dir / "plots");
  {
    std::ofstream csv(dir / "tasks.csv");
    write_csv_header(csv);
    for (const ExperimentRow& r : rows) write_csv_row(csv, r);
  }
  if (!info.full_stack_rows.empty()) {
    std::ofstream csv(dir / "tasks_full_stack.csv");
    write_csv_header(csv);
    for (const ExperimentRow& r : info.full_stack_rows) write_csv_row(csv, r);
  }

  const std::vector<std::string> sizes = static_sizes(rows);
  const std::vector<std::string> configs = distinct(rows, "static", &ExperimentRow::config);
  const std::string top_size = sizes.empty() ? "" : sizes.back();
  const std::vector<std::string> goal_predictors = {"paper", "pmiss", "early", "limit"};
  const std::vector<std::string> aux_predictors = {"paper", "off", "latest5", "all", "window", "autoaux", "pmiss", "pmissv", "limit"};

  auto ran = [&rows](const char* experiment) {
    return std::any_of(rows.begin(), rows.end(), [experiment](const ExperimentRow& r) { return r.experiment == experiment; });
  };
  const bool have_static = ran("static") && !sizes.empty() && !configs.empty();
  const bool have_static_cal = ran("static-cal") && !sizes.empty() && !configs.empty();
  const bool have_corridor = ran("corridor");
  const bool have_corridor_cal = ran("corridor-cal");
  const bool have_aux_cal = ran("aux-return-cal");
  const bool have_shared = ran("shared-route");
  const bool have_aux = ran("aux-return");
  const bool have_warehouse = ran("warehouse");
  const bool have_rows = !rows.empty();
  const double risk = info.jobs.empty() ? 0.5 : info.jobs.front().first.risk_level;
  const double early_risk = info.jobs.empty() ? 0.7 : info.jobs.front().first.early_risk_level;
  std::ostringstream md;
  md << "# Punctual on the simulator: the paper's evaluation, and beyond it\n\n";
  md << "Generated by `punctual-experiments` from the task rows in [tasks.csv](tasks.csv) (one row per task, "
        "learning runs included): every rate below is computed from those rows.\n\n";
  md << "- Regenerate: `" << info.command << "` (`deploy/experiments.sh` does it all on a fresh machine: installs, "
        "builds, starts a throwaway PostgreSQL for the full-stack run and runs this at full size)\n";
  md << "- Size: " << (info.quick ? "**quick** (small sizes, for the test)" : "full (the paper's sizes)")
     << "; seed " << info.seed << "; " << info.jobs.size() << " simulation runs in " << info.parallel
     << " parallel processes; wall time " << fixed(info.wall_s, 0) << " s.\n";
  md << "- Reference predictor: the paper's formula as the in-process prediction service computes it "
        "(`PredictionEngine` over a `MemoryHistoryStore`, column `paper`). The other predictors are computed "
        "beside it on the same tasks from the same store with the core functions (`predict`, "
        "`apply_majority_rule`, `miss_probability_at_goal`, `early_miss_probability`, `AutoAuxiliary`).\n"
        "- Every predictor reads a task's history when the task starts (`prediction.history_read: task_start`, "
        "the service's default and the paper's III-A): records of tasks that finish while it runs count from "
        "the next task on, for the engine and the columns beside it alike.\n";
  md << "- A verdict is judged when the task completed (an aborted task has no outcome); "
        "\"miss\" is the positive class (TP = predicted miss and missed). 95 % intervals are Wilson score "
        "intervals. \"median lead s\" is the median, over the misses a predictor caught, of the seconds between "
        "its decision and the deadline. \"of limit\" is the predictor's rate as a share of the limit's on the "
        "same tasks.\n\n";

  md << "## Predictors\n\n"
     << "| column | what |\n|---|---|\n"
     << "| paper | the engine's published verdict: (1) DL − CET ≥ TAT − PAT + TAFO + TMO, at the goal |\n"
     << "| off | core `predict()` without the auxiliary mechanism (equals `paper` whenever the engine's mechanism is off) |\n"
     << "| latest5 / all / window | the formula with the auxiliary correction of the latest 5 / all / the time-window "
        "records (window = the period of the scenario's activity table the task starts in, e.g. 10:00–12:00) |\n"
     << "| autoaux | the automatic auxiliary mechanism (core `AutoAuxiliary`, fed after each judged task whether off, "
        "latest5, all and window were right) |\n"
     << "| pmiss | P(miss) at the goal (core `miss_probability_at_goal`) ≥ " << fixed(risk, 2) << "; Brier over P(miss) |\n"
     << "| pmissv | the same with the robot's outbound velocity (`condition_on_velocity`: when obstacles were met, the "
        "return leg scaled by the history's mean velocity over the outbound one) |\n"
     << "| early | early warning: core `early_miss_probability` on every progress report from the start; MISS when it "
        "reached " << fixed(early_risk, 2) << " on the way out or P(miss) reached " << fixed(risk, 2) << " at the goal; Brier over P(miss) half way to the goal |\n"
     << "| limit | the best any predictor could do with what is known at the goal: the process forks at GoalReached, "
        "each child re-seeds the simulation's noise and runs the task to its end; majority of the children's "
        "outcomes; Brier over the share of children that missed |\n\n";

  // ---- headline ----
  md << "## Headline\n\n";
  {
    std::vector<Selection> sel;
    for (const std::string& s : sizes) sel.push_back({"static", "all", s, "predict", "paper", paper_static(s)});
    sel.push_back({"corridor", "corridor", "all", "predict", "paper", "> 90 %"});
    sel.push_back({"corridor", "corridor", "all", "predict", "limit", ""});
    sel.push_back({"aux-return", "corridor_return", "all", "B", "paper", "a few wrong (forced)"});
    sel.push_back({"aux-return", "corridor_return", "all", "C", "paper", "correct again"});
    for (const std::string& s : sizes) sel.push_back({"static-cal", "all", s, "predict", "paper", paper_static(s)});
    sel.push_back({"static", "all", top_size, "predict", "limit", ""});
    sel.push_back({"static-cal", "all", top_size, "predict", "limit", ""});
    sel.push_back({"corridor-cal", "corridor", "all", "predict", "paper", "> 90 %"});
    sel.push_back({"aux-return-cal", "corridor_return", "all", "B", "paper", "a few wrong (forced)"});
    sel.push_back({"aux-return-cal", "corridor_return", "all", "C", "paper", "correct again"});
    sel.push_back({"warehouse", "warehouse", "all", "peak", "window", ""});
    sel.push_back({"warehouse", "warehouse", "all", "peak", "off", ""});
    sel.push_back({"shared-route", "paper_c1", "all", "predict", "paper", ""});
    sel.push_back({"shared-route", "paper_c1", "all", "predict", "perrobot", ""});
    write_rate_table(md, rows, sel);
  }
  md << "Experiments ending in `-cal` ran under the calibrated drive noise, the others under the legacy one; the "
        "warehouse and the shared route run calibrated robots only (they need distinct persistent factors).\n\n";

  // ---- V-A ----
  const std::map<std::string, std::vector<double>> paper3 = {
      {"paper_c1", {40.97, 42.56, 45.12, 99.95, 102.24, 104.73}},
      {"paper_c2", {41.22, 44.23, 45.78, 102.23, 104.32, 106.23}},
      {"paper_c3", {43.83, 46.33, 48.56, 105.34, 108.77, 110.97}}};
  // Spread of the legs and their correlation over the clean static tasks of an experiment,
  // each centred on its run's mean (so that the rooms' different means do not show up as a
  // correlation).
  struct LegSpread {
    std::size_t n = 0;
    double pt_sd = 0.0, rt_sd = 0.0, tt_sd = 0.0, corr = 0.0;
  };
  auto leg_spread = [&rows](const std::string& experiment) {
    std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> groups;
    for (const ExperimentRow& r : rows) {
      if (r.experiment == experiment && r.end == "completed" && r.fixed_out + r.fixed_ret + r.moving_out + r.moving_ret == 0) {
        auto& g = groups[r.config + "/" + r.size];
        g.first.push_back(r.pt_s);
        g.second.push_back(r.tt_s - r.pt_s);
      }
    }
    std::vector<double> pt, rt, tt;
    for (auto& [key, g] : groups) {
      const double mp = min_mean_max(g.first).mean, mr = min_mean_max(g.second).mean;
      for (std::size_t i = 0; i < g.first.size(); ++i) {
        pt.push_back(g.first[i] - mp);
        rt.push_back(g.second[i] - mr);
        tt.push_back(pt.back() + rt.back());
      }
    }
    return LegSpread{pt.size(), stddev(pt), stddev(rt), stddev(tt), correlation(pt, rt)};
  };
  auto write_va = [&](const std::string& experiment) {
    const bool cal = experiment == "static-cal";
    md << "Per configuration and history size: learning mode until the history holds that many records (the "
          "history's capacity is that size, so the oldest record is replaced), then prediction mode with "
          "DL = the TAT read from the history right before each task. Correct prediction rate of the paper's "
          "formula (engine), with its 95 % interval:\n\n";
    md << "| configuration" << (cal ? " (" + experiment + ")" : std::string()) << " |";
    for (const std::string& s : sizes) md << " " << s << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < sizes.size(); ++i) md << "---|";
    md << "\n";
    for (const std::string& c : configs) {
      md << "| " << c << " |";
      for (const std::string& s : sizes) {
        const RateCell cell = rate_of(rows, experiment, c, s, "predict", "paper");
        md << " " << format_rate(cell.correct, cell.judged) << " "
           << (cell.judged ? interval_text(wilson_interval(cell.correct, cell.judged)) : "") << " |";
      }
      md << "\n";
    }
    md << "| paper (C1–C3) |";
    for (const std::string& s : sizes) md << " " << (paper_static(s).empty() ? "—" : paper_static(s)) << " |";
    md << "\n\n";

    // Table III
    md << "### " << (cal ? "Calibration: the calibrated robot against Table III" : "Table III: execution times at history size " + top_size)
       << "\n\n";
    if (cal) {
      md << "The calibrated preset's sizes were fitted to the spreads of Table III (mean − min and max − mean of PT "
            "and TT, per configuration) by `punctual-experiments --calibrate`, without the correct-prediction "
            "rates: the procedure, the fit and its residuals are in [calibration.md](calibration.md). Below, what "
            "the simulation then does with them: the prediction-mode tasks at history size " << top_size
         << " (seconds). Δ = ours − paper.\n\n";
    } else {
      md << "Over the prediction-mode tasks (seconds; the paper's figures beside ours).\n\n";
    }
    md << "| config | time | ours min | ours mean | ours max | paper min | paper mean | paper max |"
       << (cal ? " Δ min | Δ mean | Δ max | Δ spread |" : "") << "\n|---|---|---:|---:|---:|---:|---:|---:|"
       << (cal ? "---:|---:|---:|---:|" : "") << "\n";
    double sq = 0.0;
    std::size_t nsq = 0;
    for (const std::string& c : configs) {
      std::vector<double> pt, tt;
      for (const ExperimentRow& r : rows) {
        if (selects(r, experiment, c, top_size, "predict") && r.end == "completed") {
          pt.push_back(r.pt_s);
          tt.push_back(r.tt_s);
        }
      }
      const auto p = paper3.count(c) ? paper3.at(c) : std::vector<double>(6, std::nan(""));
      const MinMeanMax a = min_mean_max(pt), b = min_mean_max(tt);
      auto line = [&](const char* what, const MinMeanMax& o, double pmin, double pmean, double pmax) {
        md << "| " << c << " | " << what << " | " << fixed(o.min, 2) << " | " << fixed(o.mean, 2) << " | " << fixed(o.max, 2)
           << " | " << fixed(pmin, 2) << " | " << fixed(pmean, 2) << " | " << fixed(pmax, 2) << " |";
        if (cal) {
          const double lo = (o.mean - o.min) - (pmean - pmin), hi = (o.max - o.mean) - (pmax - pmean);
          sq += lo * lo + hi * hi;
          nsq += 2;
          md << " " << fixed(o.min - pmin, 2) << " | " << fixed(o.mean - pmean, 2) << " | " << fixed(o.max - pmax, 2) << " | "
             << fixed((o.max - o.min) - (pmax - pmin), 2) << " |";
        }
        md << "\n";
      };
      line("PT", a, p[0], p[1], p[2]);
      line("TT", b, p[3], p[4], p[5]);
    }
    md << "\n";
    if (cal && nsq > 0) {
      md << "RMS of the spread residuals (mean − min, max − mean) over the " << nsq << " numbers: "
         << fixed(std::sqrt(sq / static_cast<double>(nsq)), 2)
         << " s. The means are the rooms' geometry and speeds, plus the start delay's mean, less what the paper robot's own "
            "factor (fitted to the means after the spreads) takes off.\n\n";
    }

    const LegSpread ls = leg_spread(experiment);
    if (!cal) {
      md << "Every static task met no unknown obstacle, so (3) applies and, with DL = TAT, the formula says MEET "
            "exactly when CET = PT ≤ PAT, while the task meets its deadline when TT ≤ TAT. The verdict is right "
            "when the outbound and the return leg are on the same side of their means. ";
    }
    md << "Measured over the " << ls.n << " clean " << experiment << " tasks (each centred on its run's mean): s.d. of PT "
       << fixed(ls.pt_sd, 2) << " s, of the return leg " << fixed(ls.rt_sd, 2) << " s, of TT " << fixed(ls.tt_sd, 2)
       << " s, correlation of PT and the return leg " << fixed(ls.corr, 2)
       << ". The error of PAT and TAT from n records is about s.d./√n (" << fixed(ls.pt_sd / std::sqrt(50.0), 2)
       << " s for PT at n = 50): a larger history barely moves the verdict, so the rate depends on how much of TT's "
          "spread PT already shows, not on the history size. The limit column below is the best any predictor "
          "could reach given the state at the goal.\n\n";
    std::vector<Selection> sel;
    for (const std::string& c : configs) {
      for (const std::string& s : sizes) {
        for (const std::string& p : goal_predictors) {
          sel.push_back({experiment, c, s, "predict", p, p == "paper" ? paper_static(s) : ""});
        }
      }
    }
    for (const std::string& s : sizes) {
      for (const std::string& p : goal_predictors) sel.push_back({experiment, "all", s, "predict", p, p == "paper" ? paper_static(s) : ""});
    }
    write_rate_table(md, rows, sel);
  };
  md << "## V-A: static environment\n\n";
  md << "Under two drive-noise presets (sim_fleet/README.md, \"Drive noise\"): **legacy** (each leg draws its own "
        "speed factor; slip and jitter), the robot this report had before, and **calibrated** (the components "
        "fitted to the paper's Table III). Both run the same rooms, sizes and protocol.\n\n";
  md << "### V-A under the legacy preset\n\n";
  write_va("static");
  md << picture(have_static, "Fig. 5", "fig5_static_rate_per_config.png")
     << picture(have_static, "Fig. 6", "fig6_rate_vs_history.png");
  if (have_static_cal) {
    md << "### V-A under the calibrated preset\n\n";
    write_va("static-cal");
    write_climb(md, rows, configs, sizes, info.seed);
  }

  // ---- V-B ----
  md << "## V-B: the corridor (real environment)\n\n";
  {
    std::size_t boxes = 0, with_obstacles = 0, predicted = 0;
    for (const ExperimentRow& r : rows) {
      if (!selects(r, "corridor", "all", "all", "all")) continue;
      ++predicted;
      if (r.fixed_ret > r.fixed_out) ++boxes;
      if (r.fixed_out + r.moving_out + r.fixed_ret + r.moving_ret > 0) ++with_obstacles;
    }
    md << "History of " << (rows.empty() ? "" : distinct(rows, "corridor", &ExperimentRow::size).empty() ? "" : distinct(rows, "corridor", &ExperimentRow::size)[0])
       << " clean learning runs, then prediction mode with DL drawn uniformly in [TAT − 30 s, TAT + 30 s], chairs "
          "put on the path at each task, a person walking between the doors, and the scenario's box that "
          "sometimes appears on the way back only; auxiliary mechanism off. Of the "
       << predicted << " prediction-mode tasks, " << with_obstacles << " met unknown obstacles and " << boxes
       << " met more fixed ones on the way back than on the way out.\n\n";
  }
  {
    std::vector<Selection> sel;
    for (const std::string& p : predictor_columns()) sel.push_back({"corridor", "corridor", "all", "predict", p, p == "paper" ? "> 90 %" : ""});
    write_rate_table(md, rows, sel);
  }
  md << picture(have_corridor, "corridor", "corridor_predictors.png");
  if (!info.full_stack_rows.empty()) write_full_stack(md, rows, info);

  // ---- IV ----
  md << "## IV: the auxiliary mechanism\n\n";
  md << "### Obstacles on the way back only (corridor_return)\n\n";
  md << "The corridor with two boxes put on the way back once the robot has reached its goal "
        "(`sim_fleet/experiments/scenarios/corridor_return.yaml`). Phase A: chairs and people only. Phase B: the "
        "boxes too, the engine's auxiliary mechanism off. Phase C: the same, the engine's mechanism on with the "
        "latest N = 5 (an `AuxiliaryCommand` at the phase start). `off`, `latest5`, `all`, `window` and `autoaux` "
        "are computed on every task of every phase, so they compare on the same tasks.\n\n";
  {
    std::vector<Selection> sel;
    for (const char* ph : {"A", "B", "C", "B+C"}) {
      for (const std::string& p : aux_predictors) {
        std::string paper;
        if (p == "paper" && std::string(ph) == "B") paper = "a few wrong (forced)";
        if (p == "paper" && std::string(ph) == "C") paper = "correct again";
        sel.push_back({"aux-return", "corridor_return", "all", ph, p, paper});
      }
    }
    write_rate_table(md, rows, sel);
  }
  {
    std::map<std::string, std::map<std::string, std::size_t>> dif;
    for (const ExperimentRow& r : rows) {
      if (!selects(r, "aux-return", "all", "all", "all")) continue;
      const int d = r.fixed_ret - r.fixed_out;
      dif[r.phase][d > 0 ? "more" : d < 0 ? "fewer" : "same"]++;
    }
    md << "Fixed unknown obstacles on the way back against the way out (DifObstacles sign), per phase:\n\n"
       << "| phase | more | same | fewer |\n|---|---:|---:|---:|\n";
    for (auto& [ph, m] : dif) md << "| " << ph << " | " << m["more"] << " | " << m["same"] << " | " << m["fewer"] << " |\n";
    md << "\n" << picture(have_aux, "aux", "aux_phases.png");
  }
  if (have_corridor_cal || have_aux_cal) {
    md << "### V-B and IV under the calibrated preset\n\n"
       << "The corridor and the return-leg obstacles again, same protocol and sizes, the robot driving with the "
          "calibrated noise (no re-simulation limit for these two: it is the costliest part of the evaluation and "
          "the legacy runs above have it).\n\n";
    std::vector<Selection> sel;
    for (const std::string& p : predictor_columns()) {
      if (p != "limit") sel.push_back({"corridor-cal", "corridor", "all", "predict", p, p == "paper" ? "> 90 %" : ""});
    }
    for (const char* ph : {"A", "B", "C", "B+C"}) {
      for (const std::string& p : aux_predictors) {
        if (p == "limit") continue;
        std::string paper;
        if (p == "paper" && std::string(ph) == "B") paper = "a few wrong (forced)";
        if (p == "paper" && std::string(ph) == "C") paper = "correct again";
        sel.push_back({"aux-return-cal", "corridor_return", "all", ph, p, paper});
      }
    }
    write_rate_table(md, rows, sel);
  }
  md << "### Time-window criterion in the warehouse\n\n";
  md << "The warehouse scenario (its racks, pickers, forklift, pallets and boxes redrawn every 10–15 min, "
        "more of them in the 10:00–12:00 and 14:00–16:00 peaks and fewer over lunch), each robot on one route "
        "(so that each route gathers history within the day), DL = TAT + U[−20 s, +40 s] (the scenario's "
        "policy). Subsets by the activity at the task's start: peak (factor > 1), normal, quiet (lunch). "
        "`window` consults only the auxiliary records started in the same period of the day.\n\n";
  {
    std::vector<Selection> sel;
    for (const char* sub : {"peak", "normal", "quiet", "all"}) {
      for (const char* p : {"off", "latest5", "all", "window", "autoaux", "pmiss", "pmissv", "perrobot", "early"}) {
        sel.push_back({"warehouse", "warehouse", "all", sub, p, ""});
      }
    }
    write_rate_table(md, rows, sel);
  }
  md << picture(have_warehouse, "warehouse", "warehouse_criteria.png");
  {
    std::map<std::string, std::map<std::string, std::size_t>> choice;
    for (const ExperimentRow& r : rows) {
      if (r.phase != "learning" && !r.auto_choice.empty()) choice[r.experiment][r.auto_choice]++;
    }
    md << "What the automatic auxiliary mechanism chose (tasks per criterion):\n\n| experiment | none | latest_n | all | time_window |\n|---|---:|---:|---:|---:|\n";
    for (auto& [e, m] : choice) {
      md << "| " << e << " | " << m["none"] << " | " << m["latest_n"] << " | " << m["all"] << " | " << m["time_window"] << " |\n";
    }
    md << "\n";
  }

  // ---- fleet: shared against per-robot history ----
  md << "## A fleet on one route: fleet-shared against per-robot history\n\n";
  {
    std::map<std::string, std::size_t> per_robot;
    for (const ExperimentRow& r : rows) {
      if (r.experiment == "shared-route" && r.phase != "learning") per_robot[r.robot]++;
    }
    md << "The paper has one robot; a fleet shares a route's history between robots that are not alike. "
          "`perrobot` keys the history by robot as well as by route (the formula, no auxiliary mechanism, once "
          "the robot has " << 10 << " records of the route); `paper` and `off` use the route's history of the whole "
          "fleet.\n\n"
       << "- **Shared route** (`shared-route`): the calibrated robot in paper_c1 as a fleet of " << per_robot.size()
       << " robots, each with its own persistent factor (s.d. " << fixed(sim::noise_preset("calibrated-fleet")->robot_speed_sd, 3)
       << "), one of them drawn at random for each task; the paper's protocol otherwise (learning until the route's "
          "history is full, then DL = TAT).\n"
          "- **Warehouse**: each robot has its own dock and route, so the route's history is already that robot's: "
          "`perrobot` equals `off` there by construction (a check, not a finding).\n\n";
    std::vector<Selection> sel;
    for (const char* p : {"paper", "off", "perrobot", "pmiss", "early"}) sel.push_back({"shared-route", "paper_c1", "all", "predict", p, ""});
    for (const char* p : {"off", "perrobot"}) sel.push_back({"warehouse", "warehouse", "all", "all", p, ""});
    write_rate_table(md, rows, sel);
    if (have_shared) {
      // Why: the robots' own mean times against the fleet's.
      std::map<std::string, std::vector<double>> tt_of;
      std::vector<double> all_tt;
      for (const ExperimentRow& r : rows) {
        if (r.experiment == "shared-route" && r.end == "completed") {
          tt_of[r.robot].push_back(r.tt_s);
          all_tt.push_back(r.tt_s);
        }
      }
      md << "| robot | tasks | mean TT s | against the fleet's mean s |\n|---|---:|---:|---:|\n";
      const double m = min_mean_max(all_tt).mean;
      for (const auto& [robot, v] : tt_of) {
        md << "| " << robot << " | " << v.size() << " | " << fixed(min_mean_max(v).mean, 2) << " | "
           << (min_mean_max(v).mean >= m ? "+" : "") << fixed(min_mean_max(v).mean - m, 2) << " |\n";
      }
      md << "\n";
    }
  }

  // ---- beyond: probabilities and early warning ----
  md << "## Beyond the paper: P(miss), early warning, and the limit\n\n";
  {
    std::vector<double> p_goal, p_goal_v, p_mid, p_start, p_limit;
    std::vector<bool> m_goal, m_goal_v, m_mid, m_start, m_limit;
    for (const ExperimentRow& r : rows) {
      if (r.phase == "learning" || r.missed.empty()) continue;
      const bool missed = r.missed == "1";
      if (r.p_miss >= 0.0) { p_goal.push_back(r.p_miss); m_goal.push_back(missed); }
      if (r.p_miss_v >= 0.0) { p_goal_v.push_back(r.p_miss_v); m_goal_v.push_back(missed); }
      if (r.p_mid >= 0.0) { p_mid.push_back(r.p_mid); m_mid.push_back(missed); }
      if (r.p_start >= 0.0) { p_start.push_back(r.p_start); m_start.push_back(missed); }
      if (r.limit_p >= 0.0) { p_limit.push_back(r.limit_p); m_limit.push_back(missed); }
    }
    md << "Brier score of each P(miss) over every judged task of every experiment (lower is better; "
          "always saying the base rate scores base × (1 − base)):\n\n"
       << "| P(miss) | tasks | Brier |\n|---|---:|---:|\n";
    auto brier_row = [&md](const char* name, const std::vector<double>& p, const std::vector<bool>& m) {
      if (p.empty()) {
        md << "| " << name << " | 0 | — |\n";
        return;
      }
      md << "| " << name << " | " << p.size() << " | " << fixed(score_probabilities(p, m).brier, 3) << " |\n";
    };
    brier_row("early, at the first progress report", p_start, m_start);
    brier_row("early, half way to the goal", p_mid, m_mid);
    brier_row("at the goal (pmiss)", p_goal, m_goal);
    brier_row("at the goal, with the outbound velocity (pmissv)", p_goal_v, m_goal_v);
    brier_row("limit (share of re-simulated legs that missed)", p_limit, m_limit);
    md << "\nReliability of P(miss) at the goal (all experiments, ten equal bins):\n\n"
       << "| bin | tasks | mean P(miss) | observed miss share |\n|---|---:|---:|---:|\n";
    const fs::path dat = dir / "plots" / "reliability.dat";
    std::ofstream f(dat);
    if (!p_goal.empty()) {
      const ProbabilityScore score = score_probabilities(p_goal, m_goal, 10);
      for (const ReliabilityBin& b : score.bins) {
        if (b.count == 0) continue;
        md << "| " << fixed(b.low, 1) << "–" << fixed(b.high, 1) << " | " << b.count << " | " << fixed(b.mean_predicted, 3)
           << " | " << fixed(b.observed, 3) << " |\n";
        f << "goal " << b.mean_predicted << " " << b.observed << " " << b.count << "\n";
      }
    }
    f << "\n\n";
    if (!p_mid.empty()) {
      for (const ReliabilityBin& b : score_probabilities(p_mid, m_mid, 10).bins) {
        if (b.count > 0) f << "mid " << b.mean_predicted << " " << b.observed << " " << b.count << "\n";
      }
    }
    f << "\n\n";
    if (!p_limit.empty()) {
      for (const ReliabilityBin& b : score_probabilities(p_limit, m_limit, 10).bins) {
        if (b.count > 0) f << "limit " << b.mean_predicted << " " << b.observed << " " << b.count << "\n";
      }
    }
    md << "\n" << picture(have_rows, "reliability", "reliability.png");
  }
  {
    md << "### Early warning against the single check at the goal\n\n"
       << "Over the tasks that missed their deadline: how many each approach flagged, and how long before the "
          "deadline (lead = DL − the time of the decision; the paper's check is at CET, the early warning at the "
          "first progress report on the way out where P(miss) ≥ " << fixed(early_risk, 2) << ", else at the goal)."
        "\n\n"
       << "| experiment | misses | paper caught | paper median lead s | early caught | early median lead s | early first warned before the goal | median gain s (both caught) |\n"
       << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
    const fs::path dat = dir / "plots" / "lead.dat";
    std::ofstream f(dat);
    std::vector<double> all_paper, all_early;
    for (const char* e : {"static", "static-cal", "corridor", "corridor-cal", "aux-return", "aux-return-cal", "warehouse", "shared-route"}) {
      std::size_t misses = 0, before_goal = 0;
      std::vector<double> lp, le, gain;
      for (const ExperimentRow& r : rows) {
        if (r.experiment != e || r.phase == "learning" || r.missed != "1" || r.paper.empty() || r.early.empty()) continue;
        ++misses;
        const auto a = lead_of(r, "paper");
        const auto b = lead_of(r, "early");
        if (a) lp.push_back(*a);
        if (b) le.push_back(*b);
        if (b && r.warn_s < r.cet_s) ++before_goal;
        if (a && b) gain.push_back(*b - *a);
      }
      all_paper.insert(all_paper.end(), lp.begin(), lp.end());
      all_early.insert(all_early.end(), le.begin(), le.end());
      md << "| " << e << " | " << misses << " | " << lp.size() << " | " << (lp.empty() ? "—" : fixed(median(lp), 1)) << " | "
         << le.size() << " | " << (le.empty() ? "—" : fixed(median(le), 1)) << " | " << before_goal << " | "
         << (gain.empty() ? "—" : fixed(median(gain), 1)) << " |\n";
    }
    std::sort(all_paper.begin(), all_paper.end());
    std::sort(all_early.begin(), all_early.end());
    for (std::size_t i = 0; i < all_paper.size(); ++i) f << all_paper[i] << " " << all_paper.size() - i << "\n";
    f << "\n\n";
    for (std::size_t i = 0; i < all_early.size(); ++i) f << all_early[i] << " " << all_early.size() - i << "\n";
    md << "\n" << picture(have_rows, "lead time", "lead_time.png");
  }
  {
    md << "### The limit\n\n"
       << "Per prediction, the process forked at the goal into M children with fresh noise (same world state: "
          "the obstacles present, the people where they were, the robot's pose and slip state), each running the "
          "task to its end. The majority verdict is compared with what the task itself did (one more draw of the "
          "same distribution), so even the limit is wrong on close calls; its expected rate, the mean of "
          "max(p, 1 − p) over the children's miss share p, is what the best verdict scores on average.\n\n"
       << "| experiment | tasks | limit rate | limit expected rate | paper on the same tasks | pmiss on the same tasks |\n"
       << "|---|---:|---:|---:|---:|---:|\n";
    for (const char* e : {"static", "static-cal", "corridor", "aux-return"}) {
      std::size_t n = 0, lim = 0, pap = 0, pm = 0;
      double expected = 0.0;
      for (const ExperimentRow& r : rows) {
        if (r.experiment != e || r.phase == "learning" || r.missed.empty() || r.limit.empty() || r.paper.empty()) continue;
        const bool missed = r.missed == "1";
        ++n;
        lim += (r.limit == "miss") == missed ? 1 : 0;
        pap += (r.paper == "miss") == missed ? 1 : 0;
        pm += !r.pmiss.empty() && (r.pmiss == "miss") == missed ? 1 : 0;
        expected += std::max(r.limit_p, 1.0 - r.limit_p);
      }
      if (n == 0) continue;
      md << "| " << e << " | " << n << " | " << format_rate(lim, n) << " | " << pct(expected / static_cast<double>(n)) << " | "
         << format_rate(pap, n) << " | " << format_rate(pm, n) << " |\n";
    }
    md << "\n";
  }
  {
    md << "### Every predictor, every experiment\n\n";
    std::vector<Selection> sel;
    for (const std::string& p : predictor_columns()) sel.push_back({"static", "all", "all", "predict", p, ""});
    for (const std::string& p : predictor_columns()) sel.push_back({"corridor", "corridor", "all", "predict", p, ""});
    for (const std::string& p : predictor_columns()) sel.push_back({"aux-return", "corridor_return", "all", "all", p, ""});
    for (const std::string& p : predictor_columns()) sel.push_back({"static-cal", "all", "all", "predict", p, ""});
    for (const std::string& p : predictor_columns()) {
      if (p != "limit") sel.push_back({"corridor-cal", "corridor", "all", "predict", p, ""});
    }
    for (const std::string& p : predictor_columns()) {
      if (p != "limit") sel.push_back({"aux-return-cal", "corridor_return", "all", "all", p, ""});
    }
    for (const std::string& p : predictor_columns()) {
      if (p != "limit") sel.push_back({"warehouse", "warehouse", "all", "all", p, ""});
    }
    for (const std::string& p : predictor_columns()) {
      if (p != "limit") sel.push_back({"shared-route", "paper_c1", "all", "predict", p, ""});
    }
    write_rate_table(md, rows, sel);
  }

  // ---- where and why ----
  md << "## Where and why ours differ from the paper\n\n";
  {
    auto rate = [&rows](const std::string& e, const std::string& c, const std::string& sz, const std::string& sub,
                        const std::string& p) { return rate_of(rows, e, c, sz, sub, p); };
    auto share = [](const RateCell& c) { return c.judged ? static_cast<double>(c.correct) / static_cast<double>(c.judged) : 0.0; };
    auto ci = [](const RateCell& c) { return wilson_interval(c.correct, c.judged); };
    auto compare = [&](const RateCell& a, const RateCell& b) -> std::string {
      if (a.judged == 0 || b.judged == 0) return "cannot be compared (no judged task)";
      const RateInterval x = ci(a), y = ci(b);
      if (x.low > y.high) return "higher than";
      if (x.high < y.low) return "lower than";
      return "not distinguishable from";
    };
    if (!sizes.empty()) {
      auto climb = [&](const std::string& e) {
        const RateCell lo = rate(e, "all", sizes.front(), "predict", "paper");
        const RateCell hi = rate(e, "all", sizes.back(), "predict", "paper");
        const RateCell lim = rate(e, "all", sizes.back(), "predict", "limit");
        std::ostringstream o;
        o << format_rate(lo.correct, lo.judged) << " at " << sizes.front() << " and " << format_rate(hi.correct, hi.judged)
          << " at " << sizes.back() << " (" << compare(hi, lo) << " the smallest size's, 95 % intervals), limit at "
          << sizes.back() << " " << format_rate(lim.correct, lim.judged);
        return o.str();
      };
      const LegSpread legacy = leg_spread("static");
      md << "- **Static rate against history size (Fig. 6).** The paper's rate climbs from 52–62 % (50 records) to "
            "above 90 % (1000). Ours, pooled over C1–C3, legacy preset: " << climb("static") << ".";
      if (have_static_cal) {
        const LegSpread cal = leg_spread("static-cal");
        const RateCell clo = rate("static-cal", "all", sizes.front(), "predict", "paper");
        const RateCell chi = rate("static-cal", "all", sizes.back(), "predict", "paper");
        const bool level = chi.judged > 0 && ci(chi).high >= 0.90;
        const bool climbs = compare(chi, clo) == "higher than";
        md << " Calibrated preset: " << climb("static-cal") << ". With DL = TAT the verdict is right when TT falls on "
              "the same side of its mean as PT, so the level of the curve is set by how much of TT's spread PT "
              "already shows: legacy PT s.d. " << fixed(legacy.pt_sd, 2) << " s against TT s.d. " << fixed(legacy.tt_sd, 2)
           << " s; calibrated " << fixed(cal.pt_sd, 2) << " s against " << fixed(cal.tt_sd, 2)
           << " s (Table III's ranges say the paper's robot was like that: TT's range about PT's). What of Fig. 6 the "
              "calibrated robot reproduces: the rate at " << sizes.back() << " records "
           << (level ? "reaches the paper's > 90 % within its 95 % interval" : "stays below the paper's > 90 % (95 % interval)")
           << " and is " << (chi.judged ? pct(share(chi)) : "n/a") << " of the tasks, well above the legacy robot's; the climb "
           << (climbs ? "from the smallest to the largest size is there (the intervals do not overlap)"
                      : "from the smallest to the largest size is not: the rate is about as high at the smallest size")
           << ", because PAT and TAT are precise from the smallest history on, on either preset. The resampling in "
              "V-A measures what the climb would need instead.";
      } else {
        md << " More records only sharpen PAT and TAT, whose error at 50 records is already a small fraction of "
              "the legs' spread.";
      }
      md << "\n";
    }
    if (!have_static_cal) {
      std::vector<std::string> diffs;
      for (const std::string& c : configs) {
        const auto it = paper3.find(c);
        if (it == paper3.end()) continue;
        std::vector<double> tt;
        for (const ExperimentRow& r : rows) {
          if (selects(r, "static", c, top_size, "predict") && r.end == "completed") tt.push_back(r.tt_s);
        }
        if (tt.empty()) continue;
        diffs.push_back(c + " " + (min_mean_max(tt).mean >= it->second[4] ? "+" : "") + fixed(min_mean_max(tt).mean - it->second[4], 1) + " s");
      }
      md << "- **Table III.** The rooms were sized to the paper's times; mean TT against the paper's:";
      for (std::size_t i = 0; i < diffs.size(); ++i) md << (i ? ", " : " ") << diffs[i];
      md << ".\n";
    } else {
      md << "- **Table III.** The rooms were sized to the paper's mean times; the calibrated preset's noise sizes "
            "were fitted to its spreads (see the calibration table above and calibration.md). Under the legacy "
            "preset TT's range is much wider than PT's, in the paper's table it is about the same: no speed factor "
            "can give that (it stretches the longer return leg as much as PT), which is why the calibrated preset "
            "needs a wait before moving off, a part of PT alone.\n";
    }
    {
      const RateCell c = rate("corridor", "corridor", "all", "predict", "paper");
      const RateCell lim = rate("corridor", "corridor", "all", "predict", "limit");
      std::size_t wrong = 0, wrong_more = 0, wrong_moving = 0;
      for (const ExperimentRow& r : rows) {
        if (!selects(r, "corridor", "corridor", "all", "predict") || r.paper.empty() || r.missed.empty()) continue;
        if ((r.paper == "miss") == (r.missed == "1")) continue;
        ++wrong;
        if (r.fixed_ret > r.fixed_out) ++wrong_more;
        else if (r.moving_out + r.moving_ret > 0) ++wrong_moving;
      }
      md << "- **Corridor.** Paper: above 90 %; ours: " << format_rate(c.correct, c.judged) << " "
         << (c.judged ? interval_text(ci(c)) : "") << ", against a limit of " << format_rate(lim.correct, lim.judged)
         << ". Of the formula's " << wrong << " wrong verdicts, " << wrong_more
         << " were tasks that met more fixed obstacles on the way back than on the way out (the scenario's box "
            "that appears after the goal, which the formula cannot know), and " << wrong_moving
         << " of the rest met people. With DL spread over ±30 s around TAT most tasks are far from the deadline "
            "either way, which is why this rate is higher than the static one.\n";
    }
    {
      const RateCell b = rate("aux-return", "corridor_return", "all", "B", "paper");
      const RateCell a = rate("aux-return", "corridor_return", "all", "A", "paper");
      const RateCell c = rate("aux-return", "corridor_return", "all", "C", "paper");
      const RateCell c_off = rate("aux-return", "corridor_return", "all", "C", "off");
      const RateCell bc5 = rate("aux-return", "corridor_return", "all", "B+C", "latest5");
      const RateCell bcoff = rate("aux-return", "corridor_return", "all", "B+C", "off");
      md << "- **Auxiliary mechanism.** As in the paper, obstacles put on the way back make the formula fail: "
         << format_rate(a.correct, a.judged) << " before the boxes (A), " << format_rate(b.correct, b.judged)
         << " with them and the mechanism off (B); with the mechanism on (latest 5, C) the engine scores "
         << format_rate(c.correct, c.judged) << " where the formula alone would have scored "
         << format_rate(c_off.correct, c_off.judged) << " on the same tasks. Over B and C together latest 5 scores "
         << format_rate(bc5.correct, bc5.judged) << " against " << format_rate(bcoff.correct, bcoff.judged)
         << " without it: " << compare(bc5, bcoff) << " it (95 % intervals).\n";
    }
    {
      const RateCell w = rate("warehouse", "warehouse", "all", "peak", "window");
      const RateCell l = rate("warehouse", "warehouse", "all", "peak", "latest5");
      const RateCell o = rate("warehouse", "warehouse", "all", "peak", "off");
      const RateCell au = rate("warehouse", "warehouse", "all", "peak", "autoaux");
      md << "- **Time window in the warehouse (peak hours).** off " << format_rate(o.correct, o.judged) << ", latest 5 "
         << format_rate(l.correct, l.judged) << ", time window " << format_rate(w.correct, w.judged) << ", automatic "
         << format_rate(au.correct, au.judged) << ". The paper proposes the criterion without measuring it. Here the "
            "pallets and boxes are redrawn every 10–15 minutes, independently of the tasks, so the return leg meets "
            "more or fewer of them than the outbound leg in both directions; the auxiliary records of a route are "
            "few per period of the day, and a majority of them says little about the next task.\n";
    }
    {
      std::ostringstream parts;
      bool first = true;
      for (const char* e : {"corridor", "aux-return", "warehouse"}) {
        const RateCell pm = rate(e, "all", "all", "all", "pmiss");
        const RateCell pv = rate(e, "all", "all", "all", "pmissv");
        if (pm.judged == 0) continue;
        parts << (first ? "" : "; ") << e << " " << format_rate(pv.correct, pv.judged) << " against "
              << format_rate(pm.correct, pm.judged) << " (" << compare(pv, pm) << " it)";
        first = false;
      }
      md << "- **The robot's velocity (pmissv).** The paper stored it and did not use it. With it, P(miss) "
            "at the goal scores: "
         << parts.str()
         << " (95 % intervals). Here each leg's speed factor is drawn anew, so the way out's velocity says "
            "nothing of the way back's, and after obstacles it is lowered by the waits and detours themselves. "
            "It stays off by default (`probability.condition_on_velocity`); a fleet whose robots keep their "
            "pace from leg to leg (load, battery, wear) is where it can help.\n";
    }
    md << "\n";
  }

  // ---- checks ----
  md << "## Consistency checks\n\n";
  {
    std::size_t compared = 0, agree = 0, judged = 0, engine_agree = 0;
    for (const ExperimentRow& r : rows) {
      if (r.phase == "learning" || r.paper.empty()) continue;
      // With the engine's mechanism off (everywhere but aux-return phase C) the engine must
      // equal core predict() without it; in phase C it must equal the latest-5 verdict.
      const bool aux_on = (r.experiment == "aux-return" || r.experiment == "aux-return-cal") && r.phase == "C";
      const std::string& mine = aux_on ? r.latest5 : r.off;
      ++compared;
      if (mine == r.paper) ++agree;
      if (!r.missed.empty() && !r.engine_correct.empty()) {
        ++judged;
        if ((r.engine_correct == "1") == ((r.paper == "miss") == (r.missed == "1"))) ++engine_agree;
      }
    }
    md << "| check | result |\n|---|---|\n";
    md << "| the engine's verdict equals core `predict()` with the engine's setting | " << agree << " of " << compared << " tasks |\n";
    md << "| the engine's own outcome judgement equals the one recomputed from the row | " << engine_agree << " of " << judged << " tasks |\n";
    std::size_t aborted = 0;
    for (const ExperimentRow& r : rows) aborted += r.end == "completed" ? 0 : 1;
    {
      // One robot per route (every experiment but shared-route): its own history is the route's.
      std::size_t single = 0, same = 0;
      for (const ExperimentRow& r : rows) {
        if (r.phase == "learning" || r.experiment == "shared-route" || r.perrobot.empty()) continue;
        ++single;
        if (r.perrobot == r.off) ++same;
      }
      md << "| `perrobot` equals `off` where each route has one robot | " << same << " of " << single << " tasks |\n";
    }
    md << "| tasks not completed (aborted: not judged) | " << aborted << " of " << rows.size() << " |\n";
    std::size_t branches = 0, failures = 0;
    for (const auto& [job, s] : info.jobs) {
      branches += s.branches;
      failures += s.branch_failures;
    }
    md << "| re-simulated return legs (limit) that did not report | " << failures << " of " << branches << " |\n";
    std::string stuck;
    for (const auto& [job, s] : info.jobs) {
      if (s.stuck_at_s > 0.0) {
        stuck += (stuck.empty() ? "" : "; ") + job.name + " after " + std::to_string(s.tasks) + " tasks, at " +
                 fixed(s.stuck_at_s / 3600.0, 1) + " h simulated";
      }
    }
    md << "| runs that ended early because a robot got stuck (its rows up to then are kept) | "
       << (stuck.empty() ? std::string("none") : stuck) << " |\n\n";
    double cpu = 0.0;
    for (const auto& [job, s] : info.jobs) cpu += s.cpu_s;
    md << "CPU time of all runs (re-simulations included): " << fixed(cpu, 0) << " s, i.e. about "
       << fixed(cpu / static_cast<double>(info.parallel), 0) << " s of wall time on " << info.parallel
       << " otherwise idle cores (measured wall time: " << fixed(info.wall_s, 0) << " s).\n\n";
    md << "| run | tasks | simulated h | wall s | CPU s | engine predictions | rejected events | classifier accuracy |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& [job, s] : info.jobs) {
      md << "| " << job.name << (job.full_stack ? " (full stack)" : "") << " | " << s.tasks << " | " << fixed(s.simulated_s / 3600.0, 1) << " | " << fixed(s.wall_s, 1)
         << " | " << fixed(s.cpu_s, 1)
         << " | " << s.engine_predictions << " | " << s.engine_rejected << " | "
         << (s.classifier_accuracy > 0.0 ? fixed(s.classifier_accuracy, 3) : std::string("— (no obstacle met)")) << " |\n";
    }
    md << "\n";
  }

  {
    std::ofstream f(dir / "report.md");
    f << md.str();
  }

  // ---- plots ----
  if (!have_gnuplot()) {
    log << "report: gnuplot not found; plots skipped\n";
    return;
  }
  {
    std::vector<std::string> skipped;
    const std::pair<bool, const char*> pictures[] = {
        {have_static, "fig5_static_rate_per_config"}, {have_static, "fig6_rate_vs_history"},
        {have_corridor, "corridor_predictors"},       {have_aux, "aux_phases"},
        {have_warehouse, "warehouse_criteria"},       {have_rows, "reliability"},
        {have_rows, "lead_time"}};
    for (const auto& [drawn, name] : pictures) {
      if (!drawn) {
        remove_picture(dir, name);
        skipped.push_back(std::string(name) + ".png");
      }
    }
    if (!skipped.empty()) {
      log << "report: not drawn (no run of their experiment in this report):";
      for (const std::string& n : skipped) log << " " << n;
      log << "\n";
    }
  }
  std::vector<std::string> size_titles;
  for (const std::string& s : sizes) size_titles.push_back("history " + s);
  if (have_static) {
    // Groups: each room under each preset ran ("paper_c1" legacy, "paper_c1 cal" calibrated).
    std::vector<std::string> groups;
    for (const std::string& c : configs) {
      groups.push_back(c);
      if (have_static_cal) groups.push_back(c + " cal");
    }
    bar_plot(dir, "fig5_static_rate_per_config",
             have_static_cal ? "Static environment: correct prediction rate (paper formula; cal = calibrated noise)"
                             : "Static environment: correct prediction rate (paper formula)",
             groups, sizes, size_titles,
             [&](const std::string& g, const std::string& s) {
               const bool cal = g.size() > 4 && g.compare(g.size() - 4, 4, " cal") == 0;
               return rate_of(rows, cal ? "static-cal" : "static", cal ? g.substr(0, g.size() - 4) : g, s, "predict", "paper");
             },
             log, "set arrow from graph 0, first 90 to graph 1, first 90 nohead dt 2 lc rgb 'gray40'\nset xtics font ',9'\n");
  }
  if (have_static) {
    const fs::path dat = dir / "plots" / "fig6.dat";
    std::ofstream f(dat);  // closed before gnuplot reads it (below)
    f << "# size paper_mid, then legacy and calibrated pooled over the rooms: rate low high, then the limits\n";
    for (const std::string& s : sizes) {
      f << s << " " << (paper_static_mid(s) < 0 ? std::string("NaN") : fixed(paper_static_mid(s), 1));
      for (const char* e : {"static", "static-cal"}) {
        for (const char* p : {"paper", "limit"}) {
          const RateCell cell = rate_of(rows, e, "all", s, "predict", p);
          if (cell.judged == 0) {
            f << " NaN NaN NaN";
            continue;
          }
          const RateInterval ri = wilson_interval(cell.correct, cell.judged);
          f << " " << fixed(100.0 * ri.rate, 2) << " " << fixed(100.0 * ri.low, 2) << " " << fixed(100.0 * ri.high, 2);
        }
      }
      f << "\n";
    }
    f.close();
    std::ostringstream s;
    s << "set title 'Influence of the history size (paper formula, C1-C3 pooled)'\nset xlabel 'history size (records)'\n"
      << "set ylabel 'correct predictions (%)'\nset yrange [40:105]\nset grid\nset key bottom right\nset logscale x\n"
      << "set xtics (" ;
    for (std::size_t i = 0; i < sizes.size(); ++i) s << (i ? ", " : "") << sizes[i];
    s << ")\nplot '" << dat.string() << "' using 1:3:4:5 with yerrorlines lw 2 pt 7 lc rgb '#1f77b4' title 'legacy preset', "
      << "'' using ($1*1.04):9:10:11 with yerrorlines lw 2 pt 5 lc rgb '#d62728' title 'calibrated preset', "
      << "'' using ($1*0.96):6:7:8 with yerrorbars pt 6 ps 1.5 lc rgb '#1f77b4' title 'limit, legacy', "
      << "'' using ($1*1.08):12:13:14 with yerrorbars pt 4 ps 1.5 lc rgb '#d62728' title 'limit, calibrated'";
    bool any_paper = false;
    for (const std::string& sz : sizes) any_paper = any_paper || paper_static_mid(sz) >= 0.0;
    if (any_paper) s << ", '' using 1:2 with linespoints dt 2 lw 2 pt 9 lc rgb 'black' title 'paper (mid of its range)'";
    s << "\n";
    run_gnuplot(dir, "fig6_rate_vs_history", s.str(), log);
  }
  if (have_corridor) bar_plot(dir, "corridor_predictors", "Corridor: correct prediction rate per predictor", predictor_columns(), {"x"}, {"corridor"},
           [&](const std::string& g, const std::string&) { return rate_of(rows, "corridor", "corridor", "all", "predict", g); }, log,
           "set key off\nset arrow from graph 0, first 90 to graph 1, first 90 nohead dt 2 lc rgb 'gray40'\n");
  if (have_aux) bar_plot(dir, "aux_phases", "Return-leg obstacles: rate per phase", {"A", "B", "C"}, {"paper", "off", "latest5", "autoaux", "limit"},
           {"engine (paper)", "off", "latest 5", "automatic", "limit"},
           [&](const std::string& g, const std::string& s) { return rate_of(rows, "aux-return", "corridor_return", "all", g, s); }, log);
  if (have_warehouse) bar_plot(dir, "warehouse_criteria", "Warehouse: auxiliary criteria by time of day", {"peak", "normal", "quiet", "all"},
           {"off", "latest5", "all", "window", "autoaux"}, {"off", "latest 5", "all", "time window", "automatic"},
           [&](const std::string& g, const std::string& s) { return rate_of(rows, "warehouse", "warehouse", "all", g, s); }, log);
  if (have_rows) {
    const fs::path dat = dir / "plots" / "reliability.dat";
    std::ostringstream s;
    s << "set title 'Reliability of P(miss)'\nset xlabel 'predicted P(miss)'\nset ylabel 'observed share missed'\n"
      << "set xrange [0:1]\nset yrange [0:1]\nset grid\nset key top left\nset size square\n"
      << "plot x with lines dt 2 lc rgb 'gray40' title 'perfect', '" << dat.string()
      << "' index 0 using 2:3 with linespoints lw 2 pt 7 title 'at the goal', '' index 1 using 2:3 with linespoints lw 2 pt 5 "
         "title 'half way (early)', '' index 2 using 2:3 with linespoints lw 2 pt 9 title 'limit'\n";
    run_gnuplot(dir, "reliability", s.str(), log);
  }
  if (have_rows) {
    const fs::path dat = dir / "plots" / "lead.dat";
    std::ostringstream s;
    s << "set title 'Lead time on the misses caught (all experiments)'\nset xlabel 'seconds before the deadline'\n"
      << "set ylabel 'misses caught with at least this lead (count)'\nset grid\nset key top right\n"
      << "plot '" << dat.string() << "' index 0 using 1:2 with steps lw 2 title 'paper (at the goal)', '' index 1 using 1:2 "
         "with steps lw 2 title 'early warning'\n";
    run_gnuplot(dir, "lead_time", s.str(), log);
  }
}

}  // namespace punctual::experiments
