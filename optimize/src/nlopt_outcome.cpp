#include "nlopt_outcome.h"

#include <exception>
#include <new>
#include <stdexcept>

namespace pelletcal::optimize::internal {

std::string ResultNote(nlopt::result result, int max_evaluations) {
  switch (result) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
      return "";
    case nlopt::MAXEVAL_REACHED:
      return "stopped at max_evaluations = " + std::to_string(max_evaluations) +
             " before converging; its best point was kept";
    case nlopt::MAXTIME_REACHED:
      return "stopped at the time limit before converging; its best point was kept";
    case nlopt::FAILURE:
      return "failure: NLopt gave up (generic failure)";
    case nlopt::INVALID_ARGS:
      return "invalid arguments: NLopt rejected the problem set-up";
    case nlopt::OUT_OF_MEMORY:
      return "out of memory";
    case nlopt::ROUNDOFF_LIMITED:
      return "roundoff-limited: round-off stopped progress; its best point was kept";
    case nlopt::FORCED_STOP:
      return "forced stop: the run was halted before it finished; no point kept";
    default:
      return "ended with unknown NLopt result " + std::to_string(static_cast<int>(result));
  }
}

RunOutcome OutcomeOfCurrentException() {
  // Messages from NLopt never contain a newline today; cut at one anyway so that each
  // outcome stays one line.
  auto one_line = [](std::string text) {
    const std::size_t end = text.find('\n');
    if (end != std::string::npos) text.resize(end);
    return text;
  };
  try {
    throw;
  } catch (const nlopt::roundoff_limited&) {
    return {true, ResultNote(nlopt::ROUNDOFF_LIMITED, 0), false};
  } catch (const nlopt::forced_stop&) {
    return {false, ResultNote(nlopt::FORCED_STOP, 0), false};
  } catch (const std::invalid_argument& e) {
    return {false, one_line(std::string("invalid arguments: ") + e.what()), false};
  } catch (const std::bad_alloc&) {
    return {false, ResultNote(nlopt::OUT_OF_MEMORY, 0), false};
  } catch (const std::exception& e) {
    return {false, one_line(std::string("failure: ") + e.what()), false};
  } catch (...) {
    return {false, "failure: unknown error", false};
  }
}

}  // namespace pelletcal::optimize::internal
