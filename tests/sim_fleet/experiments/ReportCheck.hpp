#pragma once
/// An independent reader of the experiments' report and CSV for the tests: it parses the
/// task rows by column name and recomputes every rate the report prints, without the
/// library's code.

#include <map>
#include <string>
#include <vector>

namespace punctual::experiments::check {

/// The whole text of the file at `path` ("" when it cannot be read).
std::string slurp(const std::string& path);

/// One CSV row, by column name.
using Row = std::map<std::string, std::string>;

/// Parses a CSV (header line, comma-separated, no quoting).
std::vector<Row> parse_csv(const std::string& text);

/// A Markdown table: header cells and body rows (cells trimmed).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

/// Every Markdown table of `markdown`.
std::vector<Table> parse_tables(const std::string& markdown);

/// Judged and correct counts of `predictor` over the rows selected as the report defines:
/// config/size "all" = any, subset "all" = every phase but learning, else '+'-separated
/// phases; judged = a verdict and an outcome.
std::pair<std::size_t, std::size_t> recount(const std::vector<Row>& rows, const std::string& experiment,
                                            const std::string& config, const std::string& size,
                                            const std::string& subset, const std::string& predictor);

/// "57.0 %" for 57/100 (one decimal), "n/a" for none judged.
std::string rate_text(std::size_t correct, std::size_t judged);

/// Compares every rate table (and the V-A configuration × size table) of `markdown` with the
/// rows; returns one message per mismatch, and sets `checked` to the cells compared.
std::vector<std::string> compare_report(const std::string& markdown, const std::vector<Row>& rows,
                                        std::size_t& checked);

}  // namespace punctual::experiments::check
