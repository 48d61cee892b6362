#include "ReportCheck.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace punctual::experiments::check {

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(' ');
  return s.substr(b, e - b + 1);
}

std::size_t column(const Table& t, const std::string& name) {
  for (std::size_t i = 0; i < t.header.size(); ++i) {
    if (t.header[i] == name) return i;
  }
  return t.header.size();
}

}  // namespace

std::vector<Row> parse_csv(const std::string& text) {
  std::vector<Row> rows;
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) return rows;
  const std::vector<std::string> header = split(line, ',');
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line, ',');
    Row r;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) r[header[i]] = cells[i];
    r["#cells"] = std::to_string(cells.size());
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<Table> parse_tables(const std::string& markdown) {
  std::vector<Table> tables;
  std::istringstream in(markdown);
  std::string line;
  Table cur;
  bool in_table = false;
  auto cells_of = [](const std::string& l) {
    std::vector<std::string> parts = split(l, '|');
    std::vector<std::string> out;
    for (std::size_t i = 1; i + 1 < parts.size(); ++i) out.push_back(trim(parts[i]));
    return out;
  };
  while (std::getline(in, line)) {
    const bool is_row = !line.empty() && line[0] == '|';
    if (!is_row) {
      if (in_table) tables.push_back(cur);
      in_table = false;
      cur = Table{};
      continue;
    }
    if (!in_table) {
      cur.header = cells_of(line);
      in_table = true;
      continue;
    }
    if (line.rfind("|---", 0) == 0 || line.rfind("|:--", 0) == 0) continue;
    cur.rows.push_back(cells_of(line));
  }
  if (in_table) tables.push_back(cur);
  return tables;
}

std::pair<std::size_t, std::size_t> recount(const std::vector<Row>& rows, const std::string& experiment,
                                            const std::string& config, const std::string& size,
                                            const std::string& subset, const std::string& predictor) {
  std::size_t judged = 0, correct = 0;
  const std::vector<std::string> phases = split(subset, '+');
  for (const Row& r : rows) {
    if (r.at("experiment") != experiment) continue;
    if (config != "all" && r.at("config") != config) continue;
    if (size != "all" && r.at("size") != size) continue;
    const std::string& phase = r.at("phase");
    if (phase == "learning") continue;
    if (subset != "all") {
      bool in = false;
      for (const std::string& p : phases) in = in || p == phase;
      if (!in) continue;
    }
    const std::string& verdict = r.at(predictor);
    const std::string& missed = r.at("missed");
    if (verdict.empty() || missed.empty()) continue;
    ++judged;
    if ((verdict == "miss") == (missed == "1")) ++correct;
  }
  return {judged, correct};
}

std::string rate_text(std::size_t correct, std::size_t judged) {
  if (judged == 0) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * static_cast<double>(correct) / static_cast<double>(judged));
  return buf;
}

std::vector<std::string> compare_report(const std::string& markdown, const std::vector<Row>& rows,
                                        std::size_t& checked) {
  std::vector<std::string> problems;
  checked = 0;
  for (const Table& t : parse_tables(markdown)) {
    const std::size_t c_rate = column(t, "rate");
    if (column(t, "experiment") == 0 && column(t, "predictor") == 4 && c_rate < t.header.size()) {
      const std::size_t c_judged = column(t, "judged");
      const std::size_t c_correct = column(t, "correct");
      for (const auto& cells : t.rows) {
        if (cells.size() != t.header.size()) {
          problems.push_back("ragged rate-table row starting '" + (cells.empty() ? "" : cells[0]) + "'");
          continue;
        }
        const auto [judged, correct] = recount(rows, cells[0], cells[1], cells[2], cells[3], cells[4]);
        const std::string key = cells[0] + "/" + cells[1] + "/" + cells[2] + "/" + cells[3] + "/" + cells[4];
        ++checked;
        if (cells[c_judged] != std::to_string(judged)) problems.push_back(key + ": judged " + cells[c_judged] + ", CSV " + std::to_string(judged));
        if (cells[c_correct] != std::to_string(correct)) problems.push_back(key + ": correct " + cells[c_correct] + ", CSV " + std::to_string(correct));
        if (cells[c_rate] != rate_text(correct, judged)) problems.push_back(key + ": rate " + cells[c_rate] + ", CSV " + rate_text(correct, judged));
      }
    } else if (t.header.size() == 6 && t.header[0] == "experiment" && t.header[2] == "limit rate") {
      // The limit against the formula and P(miss), on the tasks that have all three.
      for (const auto& cells : t.rows) {
        std::size_t n = 0, lim = 0, pap = 0, pm = 0;
        for (const Row& r : rows) {
          if (r.at("experiment") != cells[0] || r.at("phase") == "learning" || r.at("missed").empty() ||
              r.at("limit").empty() || r.at("paper").empty()) {
            continue;
          }
          const bool missed = r.at("missed") == "1";
          ++n;
          lim += (r.at("limit") == "miss") == missed ? 1 : 0;
          pap += (r.at("paper") == "miss") == missed ? 1 : 0;
          pm += !r.at("pmiss").empty() && (r.at("pmiss") == "miss") == missed ? 1 : 0;
        }
        checked += 3;
        if (cells[1] != std::to_string(n)) problems.push_back("limit " + cells[0] + ": tasks " + cells[1] + ", CSV " + std::to_string(n));
        if (cells[2] != rate_text(lim, n)) problems.push_back("limit " + cells[0] + ": limit rate " + cells[2] + ", CSV " + rate_text(lim, n));
        if (cells[4] != rate_text(pap, n)) problems.push_back("limit " + cells[0] + ": paper " + cells[4] + ", CSV " + rate_text(pap, n));
        if (cells[5] != rate_text(pm, n)) problems.push_back("limit " + cells[0] + ": pmiss " + cells[5] + ", CSV " + rate_text(pm, n));
      }
    } else if (!t.header.empty() && t.header[0].rfind("configuration", 0) == 0) {
      // V-A: configurations down, history sizes across; cells "rate [low, high]". The
      // experiment is "static" unless the header names it: "configuration (static-cal)".
      std::string experiment = "static";
      const std::size_t open = t.header[0].find('(');
      if (open != std::string::npos) experiment = t.header[0].substr(open + 1, t.header[0].find(')') - open - 1);
      for (const auto& cells : t.rows) {
        if (cells.empty() || cells[0].rfind("paper (", 0) == 0) continue;
        for (std::size_t i = 1; i < cells.size() && i < t.header.size(); ++i) {
          const auto [judged, correct] = recount(rows, experiment, cells[0], t.header[i], "predict", "paper");
          const std::string want = rate_text(correct, judged);
          ++checked;
          if (cells[i].rfind(want, 0) != 0) {
            problems.push_back("V-A " + experiment + " " + cells[0] + "/" + t.header[i] + ": '" + cells[i] + "', CSV " + want);
          }
        }
      }
    }
  }
  return problems;
}

}  // namespace punctual::experiments::check
