// How a call into NLopt ended, as one line of text.
//
// NLopt's C++ wrapper reports negative result codes by throwing: std::runtime_error
// (NLOPT_FAILURE), std::invalid_argument (NLOPT_INVALID_ARGS), std::bad_alloc
// (NLOPT_OUT_OF_MEMORY), nlopt::roundoff_limited and nlopt::forced_stop. Guarded() runs a
// body that calls NLopt and turns every result and every exception into a RunOutcome, so
// that no exception leaves the library. A roundoff-limited run still returns the best point
// found (NLopt documents it as a usable result), so it is kept; the others are not.
#pragma once

#include <string>
#include <utility>

#include <nlopt.hpp>

namespace pelletcal::optimize::internal {

struct RunOutcome {
  bool usable = false;        // the returned x is a point worth keeping
  std::string note;           // one line; empty when the method converged normally
  bool budget_spent = false;  // stopped by the evaluation limit
};

// "" for the converged results (success, stopval, ftol, xtol), a note otherwise.
std::string ResultNote(nlopt::result result, int max_evaluations);

// Call only from inside a catch block: describes the active exception.
RunOutcome OutcomeOfCurrentException();

template <class Body>
RunOutcome Guarded(Body&& body, int max_evaluations) {
  try {
    const nlopt::result result = std::forward<Body>(body)();
    return {true, ResultNote(result, max_evaluations), result == nlopt::MAXEVAL_REACHED};
  } catch (...) {
    return OutcomeOfCurrentException();
  }
}

}  // namespace pelletcal::optimize::internal
