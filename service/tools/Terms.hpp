#pragma once
/// Printing a prediction's terms: a term that is not known (NaN, e.g. PAT in LEARNING mode
/// with no history) shows as "n/a", never as a number.

#include <cmath>
#include <cstdio>
#include <string>

namespace punctual {

/// `value` printed with the printf conversion `format` (one double), or "n/a" right-aligned
/// to the same width when it is NaN.
/// @param width the field width `format` pads to (0: none)
inline std::string format_term(double value, const char* format, int width = 0) {
  char text[64];
  if (std::isnan(value)) {
    std::snprintf(text, sizeof text, "%*s", width, "n/a");
  } else {
    std::snprintf(text, sizeof text, format, value);
  }
  return text;
}

}  // namespace punctual
