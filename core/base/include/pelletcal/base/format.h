// Numbers as text, the project's two formats. Both are independent of the locale as long as
// the program keeps the "C" locale (it never calls setlocale).
#pragma once

#include <string>

namespace pelletcal::base {

// Shortest text that reads back to the same double (std::to_chars): CSV, TOML, messages
// that must identify a value exactly. "nan", "inf", "-inf" for non-finite values.
std::string ShortestNumber(double value);
// printf "%.*g" with `significant` digits: tables, equations, messages for people.
// Non-finite values as printf spells them ("nan", "-nan", "inf", "-inf").
std::string SignificantNumber(double value, int significant = 6);

}  // namespace pelletcal::base
