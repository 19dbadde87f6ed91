// Shared pieces of the command-line front end: the error type every command throws for bad
// input, atomic output files, the CSV reader, number text, XML escaping and output-format
// parsing.
#pragma once

#include <csignal>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "pelletcal/base/format.h"

namespace pelletcal::cli {

inline constexpr const char* kProgramVersion = PELLETCAL_VERSION;

// Bad input: printed as one line "pelletcal: error: <message>" and exit code 2.
class UserError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses, runs the chosen subcommand and maps every failure to a one-line message and a
// non-zero exit code (2 bad input or usage, 1 run failure).
int RunApp(CLI::App& app, int argc, char** argv);

enum class Format { kTable, kJson, kCsv, kMarkdown };
// Adds --format with the given allowed values to `cmd`, storing into `out`.
void AddFormatOption(CLI::App* cmd, Format* out, bool allow_csv = true, bool allow_md = true);
// A JSON number, or null when `v` is NaN or infinite (JSON has no such numbers).
nlohmann::json FiniteOrNull(double v);

// The option value that selects `format`: "table", "json", "csv" or "md".
std::string FormatName(Format format);

// Writes `contents` to `path` atomically: a temporary file beside it, fsync, then rename, so
// an interrupted run never leaves a partial file under the final name.
void WriteFileAtomic(const std::string& path, const std::string& contents);
// Temporary name used for an atomic write of `path` (unique per process).
std::string TemporaryPathFor(const std::string& path);

// A numeric table read from CSV: a header row then rows of numbers. Empty cells, text,
// NaN and Inf are rejected with the file, line and column in the message.
struct Table {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // rows[r][c]; NaN in columns not read as numbers
  std::vector<std::vector<std::string>> cells;  // the raw text, rows[r][c]
  std::vector<int> line_numbers;                // line of each row in the file
  int ColumnIndex(const std::string& name) const;  // -1 if absent
  // Column values; throws UserError naming the column and listing the available ones.
  std::vector<double> Column(const std::string& name) const;
  std::vector<std::string> TextColumn(const std::string& name) const;
};
// Reads `path`. Only the columns in `numeric_columns` must be numeric (all if empty); other
// columns may hold text and are read as NaN.
Table ReadCsvTable(const std::string& path, const std::vector<std::string>& numeric_columns = {});
// The header row of `path` as ReadCsvTable sees it (the first line that is neither blank nor a
// '#' comment, split at commas outside double quotes, fields trimmed), for callers that pick
// columns by their header before reading the rows. A directory or a file without a header
// row is a UserError.
std::vector<std::string> ReadCsvHeader(const std::string& path);

// `text` without leading and trailing blanks (space, tab, CR, LF).
std::string Trim(std::string_view text);

// Splits "a,b,c" (trims blanks, rejects empty items with a message naming `what`).
std::vector<std::string> SplitList(const std::string& text, const std::string& what);

// The two number formats (pelletcal/base/format.h), as the program prints them:
// `significant` digits, printf "%g" style, non-finite values as NaN, Inf, -Inf (tables,
// reports, messages) ...
std::string FormatNumber(double value, int significant = 6);
// ... and the shortest text that reads back to the same double (CSV, TOML); "nan"/"inf" never
// occur in callers' data except as missing values, which they write as empty cells.
using base::ShortestNumber;

// `text` for XML, SVG or HTML character data and quoted attribute values: & < > " escaped.
std::string XmlEscape(const std::string& text);

// Ctrl-C / SIGTERM handling for long commands: while a guard lives, the signals only set a
// flag that the engine polls (RunCallbacks::should_cancel), so outputs are never half written.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};
bool InterruptRequested();
void RequestInterrupt();  // e.g. a worker thread that failed stops the others

// True when stdout/stderr is a terminal (progress bars are shown only then).
bool StderrIsTerminal();

}  // namespace pelletcal::cli
