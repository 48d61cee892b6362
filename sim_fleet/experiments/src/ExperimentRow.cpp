#include <punctual/experiments/ExperimentRow.hpp>

#include <cstdio>
#include <functional>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace punctual::experiments {
namespace {

struct Field {
  std::string name;
  std::function<std::string(const ExperimentRow&)> get;
  std::function<void(ExperimentRow&, const std::string&)> set;
};

std::string fmt_double(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// A probability or time that may be absent (-1): written empty.
std::string fmt_optional(double v, int digits) { return v < 0.0 ? std::string() : fmt_double(v, digits); }

double parse_double(const std::string& s) {
  std::size_t used = 0;
  const double v = std::stod(s, &used);
  if (used != s.size()) throw std::invalid_argument("not a number: '" + s + "'");
  return v;
}

int parse_int(const std::string& s) {
  std::size_t used = 0;
  const int v = std::stoi(s, &used);
  if (used != s.size()) throw std::invalid_argument("not an integer: '" + s + "'");
  return v;
}

#define PX_STR(member)                                                                 \
  Field {                                                                              \
#member, [](const ExperimentRow& r) { return r.member; },                            \
        [](ExperimentRow& r, const std::string& s) { r.member = s; }                   \
  }
#define PX_DBL(member, digits)                                                         \
  Field {                                                                              \
#member, [](const ExperimentRow& r) { return fmt_double(r.member, digits); },        \
        [](ExperimentRow& r, const std::string& s) { r.member = parse_double(s); }     \
  }
#define PX_OPT(member, digits)                                                         \
  Field {                                                                              \
#member, [](const ExperimentRow& r) { return fmt_optional(r.member, digits); },      \
        [](ExperimentRow& r, const std::string& s) {                                   \
          r.member = s.empty() ? -1.0 : parse_double(s);                               \
        }                                                                              \
  }
#define PX_INT(member)                                                                 \
  Field {                                                                              \
#member, [](const ExperimentRow& r) { return std::to_string(r.member); },            \
        [](ExperimentRow& r, const std::string& s) { r.member = parse_int(s); }        \
  }

const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      PX_STR(experiment), PX_STR(config),      PX_STR(size),       PX_STR(phase),
      PX_INT(trial),      PX_STR(task_id),     PX_STR(robot),      PX_STR(home),
      PX_STR(goal),       PX_DBL(start_tod_s, 1), PX_DBL(activity, 2), PX_DBL(dl_s, 3),
      PX_INT(history),    PX_DBL(pat_s, 3),    PX_DBL(tat_s, 3),   PX_DBL(cet_s, 3),
      PX_DBL(pt_s, 3),    PX_DBL(tt_s, 3),     PX_STR(end),        PX_INT(fixed_out),
      PX_INT(moving_out), PX_INT(fixed_ret),   PX_INT(moving_ret), PX_STR(paper),
      PX_STR(off),        PX_STR(latest5),     PX_STR(all),        PX_STR(window),
      PX_STR(autoaux),    PX_STR(auto_choice), PX_OPT(p_miss, 4),  PX_STR(pmiss),
      PX_OPT(p_miss_v, 4), PX_STR(pmissv),  PX_STR(perrobot),
      PX_OPT(p_start, 4), PX_OPT(p_mid, 4),    PX_STR(early),      PX_OPT(warn_s, 2),
      PX_STR(limit),      PX_OPT(limit_p, 4),  PX_INT(limit_n),    PX_STR(engine_correct),
      PX_STR(missed),
  };
  return f;
}

#undef PX_STR
#undef PX_DBL
#undef PX_OPT
#undef PX_INT

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

const std::vector<std::string>& predictor_columns() {
  static const std::vector<std::string> p = {"paper",   "off",   "latest5", "all", "window",
                                             "autoaux", "pmiss", "pmissv",  "perrobot", "early", "limit"};
  return p;
}

const VerdictText& verdict_of(const ExperimentRow& row, const std::string& name) {
  if (name == "paper") return row.paper;
  if (name == "off") return row.off;
  if (name == "latest5") return row.latest5;
  if (name == "all") return row.all;
  if (name == "window") return row.window;
  if (name == "autoaux") return row.autoaux;
  if (name == "pmiss") return row.pmiss;
  if (name == "pmissv") return row.pmissv;
  if (name == "perrobot") return row.perrobot;
  if (name == "early") return row.early;
  if (name == "limit") return row.limit;
  throw std::invalid_argument("unknown predictor '" + name + "'");
}

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Field& f : fields()) n.push_back(f.name);
    return n;
  }();
  return names;
}

void write_csv_header(std::ostream& out) {
  const auto& names = csv_columns();
  for (std::size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << names[i];
  out << '\n';
}

void write_csv_row(std::ostream& out, const ExperimentRow& row) {
  const auto& f = fields();
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::string v = f[i].get(row);
    if (v.find(',') != std::string::npos) {
      throw std::invalid_argument("csv: field " + f[i].name + " contains a comma: '" + v + "'");
    }
    out << (i ? "," : "") << v;
  }
  out << '\n';
}

std::vector<ExperimentRow> read_csv(std::istream& in) {
  std::vector<ExperimentRow> rows;
  std::string line;
  if (!std::getline(in, line)) return rows;
  const std::vector<std::string> header = split(line);
  if (header != csv_columns()) throw std::invalid_argument("csv: line 1: unexpected header");
  const auto& f = fields();
  std::size_t n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != f.size()) {
      throw std::invalid_argument("csv: line " + std::to_string(n) + ": " +
                                  std::to_string(cells.size()) + " fields, expected " +
                                  std::to_string(f.size()));
    }
    ExperimentRow row;
    for (std::size_t i = 0; i < f.size(); ++i) {
      try {
        f[i].set(row, cells[i]);
      } catch (const std::exception& e) {
        throw std::invalid_argument("csv: line " + std::to_string(n) + ": " + f[i].name + ": " +
                                    e.what());
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace punctual::experiments
