#include "common.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "pelletcal/base/format.h"

namespace pelletcal::cli {

std::string Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(first, last - first + 1));
}

namespace {

// Splits one CSV line; supports double-quoted fields with "" escapes.
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(Trim(field));
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(Trim(field));
  return fields;
}

// The header row: the first line of `in` that is neither blank nor a '#' comment, split into
// fields; empty if there is none. *line_number counts the lines read.
std::vector<std::string> ReadHeaderRow(std::istream& in, int* line_number) {
  std::string line;
  while (std::getline(in, line)) {
    ++*line_number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    return SplitCsvLine(trimmed);
  }
  return {};
}

}  // namespace

int RunApp(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return 0;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command finished with a failure it has already reported
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    std::cerr << "pelletcal: error: " << what << " (see --help)\n";
    return 2;
  } catch (const UserError& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    std::cerr << "pelletcal: error: " << what << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    std::cerr << "pelletcal: error: " << what << "\n";
    return 1;
  }
}

void AddFormatOption(CLI::App* cmd, Format* out, bool allow_csv, bool allow_md) {
  std::map<std::string, Format> map{{"table", Format::kTable}, {"json", Format::kJson}};
  if (allow_csv) map.emplace("csv", Format::kCsv);
  if (allow_md) map.emplace("md", Format::kMarkdown);
  std::string names;
  for (const auto& [name, value] : map) names += (names.empty() ? "" : "|") + name;
  cmd->add_option("--format", *out, "Output format: " + names + " (default table)")
      ->transform(CLI::CheckedTransformer(map, CLI::ignore_case));
}

nlohmann::json FiniteOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string FormatName(Format format) {
  switch (format) {
    case Format::kTable: return "table";
    case Format::kJson: return "json";
    case Format::kCsv: return "csv";
    case Format::kMarkdown: return "md";
  }
  return "table";
}

std::string TemporaryPathFor(const std::string& path) {
  static std::atomic<int> counter{0};
  const std::filesystem::path p(path);
  const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(getpid()) + "-" +
                           std::to_string(counter++);
  return (p.parent_path() / name).string();
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  const std::string tmp = TemporaryPathFor(path);
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw UserError("cannot write '" + path + "': " + std::strerror(errno));
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      const int err = errno;
      close(fd);
      std::remove(tmp.c_str());
      throw UserError("cannot write '" + path + "': " + std::strerror(err));
    }
    written += static_cast<std::size_t>(n);
  }
  fsync(fd);
  close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw UserError("cannot rename temporary file to '" + path + "': " + std::strerror(err));
  }
}

int Table::ColumnIndex(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

std::vector<double> Table::Column(const std::string& name) const {
  const int index = ColumnIndex(name);
  if (index < 0) {
    std::string available;
    for (const auto& c : columns) available += (available.empty() ? "" : ", ") + c;
    throw UserError(path + ": no column '" + name + "' (columns: " + available + ")");
  }
  std::vector<double> values;
  values.reserve(rows.size());
  for (const auto& row : rows) values.push_back(row[static_cast<std::size_t>(index)]);
  return values;
}

std::vector<std::string> Table::TextColumn(const std::string& name) const {
  if (ColumnIndex(name) < 0) Column(name);  // throws with the column list
  const auto index = static_cast<std::size_t>(ColumnIndex(name));
  std::vector<std::string> values;
  for (const auto& row : cells) values.push_back(row[index]);
  return values;
}

Table ReadCsvTable(const std::string& path, const std::vector<std::string>& numeric_columns) {
  std::ifstream in(path);
  if (!in) {
    if (!std::filesystem::exists(path)) throw UserError(path + ": no such file");
    throw UserError(path + ": cannot open for reading");
  }
  Table table;
  table.path = path;
  int line_number = 0;
  table.columns = ReadHeaderRow(in, &line_number);
  if (table.columns.empty()) throw UserError(path + ": empty file (expected a header row)");
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    if (table.columns[c].empty())
      throw UserError(path + ": header column " + std::to_string(c + 1) + " has no name");
    for (std::size_t d = 0; d < c; ++d)
      if (table.columns[d] == table.columns[c])
        throw UserError(path + ": column '" + table.columns[c] + "' appears twice in the header");
  }
  for (const auto& name : numeric_columns)
    if (table.ColumnIndex(name) < 0) table.Column(name);  // throws with the column list
  std::vector<bool> numeric(table.columns.size(), numeric_columns.empty());
  for (const auto& name : numeric_columns) numeric[static_cast<std::size_t>(table.ColumnIndex(name))] = true;

  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const auto fields = SplitCsvLine(trimmed);
    if (fields.size() != table.columns.size())
      throw UserError(path + ":" + std::to_string(line_number) + ": " + std::to_string(fields.size()) +
                      " fields, expected " + std::to_string(table.columns.size()));
    std::vector<double> row(fields.size(), std::nan(""));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      if (!numeric[c]) continue;
      const std::string& f = fields[c];
      const std::string where = path + ":" + std::to_string(line_number) + ": column '" + table.columns[c] + "'";
      if (f.empty()) throw UserError(where + " is empty");
      double value = 0.0;
      const char* begin = f.data();
      const char* end = f.data() + f.size();
      if (*begin == '+') ++begin;
      const auto [ptr, ec] = std::from_chars(begin, end, value);
      if (ec != std::errc() || ptr != end) throw UserError(where + " value '" + f + "' is not a number");
      if (!std::isfinite(value)) throw UserError(where + " value '" + f + "' is not finite");
      row[c] = value;
    }
    table.rows.push_back(std::move(row));
    table.cells.push_back(fields);
    table.line_numbers.push_back(line_number);
  }
  if (table.rows.empty()) throw UserError(path + ": no data rows after the header");
  return table;
}

std::vector<std::string> ReadCsvHeader(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw UserError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw UserError(path + ": is a directory, not a CSV file");
  std::ifstream in(path);
  if (!in) throw UserError(path + ": cannot open for reading");
  int line_number = 0;
  std::vector<std::string> header = ReadHeaderRow(in, &line_number);
  if (header.empty()) throw UserError(path + ": empty file (expected a header row)");
  return header;
}

std::vector<std::string> SplitList(const std::string& text, const std::string& what) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    item = Trim(item);
    if (item.empty()) throw UserError(what + " '" + text + "' has an empty item");
    items.push_back(item);
  }
  if (items.empty()) throw UserError(what + " is empty");
  return items;
}

std::string FormatNumber(double value, int significant) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "Inf" : "-Inf";
  return base::SignificantNumber(value, significant);
}


std::string XmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

bool StderrIsTerminal() { return isatty(2) != 0; }

namespace {
// Lock-free atomic: safe to set from a signal handler and to read from worker threads.
std::atomic<int> g_interrupted{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void OnInterruptSignal(int) { g_interrupted = 1; }
}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupted = 0;
  struct sigaction action {};
  action.sa_handler = OnInterruptSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, &old_int_);
  sigaction(SIGTERM, &action, &old_term_);
}
InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}
bool InterruptRequested() { return g_interrupted != 0; }
void RequestInterrupt() { g_interrupted = 1; }

}  // namespace pelletcal::cli
