// Reading a measured TPA curve as texture analysers and spreadsheets export it.
//
// The reader finds the file's dialect by itself (docs/simulate.md "Curve files"):
//   * a UTF-8 byte-order mark is skipped (Excel's "CSV UTF-8");
//   * the separator is the one of comma, tab and semicolon that splits the most rows into
//     numbers; with tab or semicolon a decimal comma is accepted ("1,25");
//   * title lines above the header are skipped: the header is the last text line before the
//     numbers, or the line before a units row ("Force / Distance / Time" then "g / mm / sec");
//   * several tests in one file, stacked (each with its own title and header) or side by
//     side (the header repeats time, displacement and force), are numbered 1, 2, ... in file
//     order; a file with more than one needs `test` to choose.
// Values are converted to SI from the unit in each header (or units row).
#pragma once

#include <string>
#include <vector>

#include "pelletcal/core/tpa_analysis.h"

namespace pelletcal::cli {

struct CurveFileOptions {
  std::string time_column, displacement_column, force_column;  // empty: found by name
  int test = 0;                  // 1-based; 0: the file must hold exactly one test
  bool invert_displacement = false;
};

struct CurveFileDialect {
  std::string separator;         // "comma", "tab" or "semicolon"
  bool decimal_comma = false;
  bool byte_order_mark = false;
  int header_line = 0;           // 1-based line numbers in the file
  int units_line = 0;            // 0: units in the header
  std::vector<std::string> title_lines;  // text above the header of the chosen test
  int tests = 1;                 // tests in the file
  int test = 1;                  // the one read
  std::string test_name;         // its title line, if any
};

struct LoadedCurve {
  core::TpaCurve curve;          // SI
  std::string time_column, displacement_column, force_column;  // as named in the file
  CurveFileDialect dialect;
};

// Throws UserError (one line naming the file, line, column and value) for anything it cannot read.
LoadedCurve ReadCurveFile(const std::string& path, const CurveFileOptions& options);

// A force given as "0.2", "0.2 N", "5 g", "5gf", "49 mN": in N. Throws UserError naming `flag`.
double ParseForce(const std::string& text, const std::string& flag);

}  // namespace pelletcal::cli
