#include "pelletcal/base/format.h"

#include <charconv>
#include <cstdio>

namespace pelletcal::base {

std::string ShortestNumber(double value) {
  char buffer[64];  // the longest double, -2.2250738585072014e-308, has 24 characters
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string SignificantNumber(double value, int significant) {
  char buffer[64];
  const int length = std::snprintf(buffer, sizeof buffer, "%.*g", significant, value);
  if (length >= 0 && static_cast<std::size_t>(length) < sizeof buffer) return buffer;
  std::string text(static_cast<std::size_t>(length < 0 ? 0 : length) + 1, '\0');
  std::snprintf(text.data(), text.size(), "%.*g", significant, value);
  text.pop_back();
  return text;
}

}  // namespace pelletcal::base
