// Every way an NLopt call can end maps to one line of text, and only roundoff-limited runs
// (which NLopt documents as returning a usable point) keep their point.
#include "nlopt_outcome.h"

#include <new>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace pelletcal::optimize::internal {
namespace {

template <class Exception>
RunOutcome OutcomeOf(const Exception& exception) {
  try {
    throw exception;
  } catch (...) {
    return OutcomeOfCurrentException();
  }
}

void ExpectOneLine(const std::string& text, const std::string& prefix) {
  EXPECT_EQ(text.rfind(prefix, 0), 0u) << text;
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
}

TEST(NloptOutcome, ExceptionsBecomeOneLineTexts) {
  RunOutcome o = OutcomeOf(nlopt::roundoff_limited());
  EXPECT_TRUE(o.usable);
  ExpectOneLine(o.note, "roundoff-limited");
  o = OutcomeOf(nlopt::forced_stop());
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "forced stop");
  o = OutcomeOf(std::invalid_argument("bounds\ninconsistent"));
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "invalid arguments: bounds");
  o = OutcomeOf(std::bad_alloc());
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "out of memory");
  o = OutcomeOf(std::runtime_error("nlopt failure"));
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "failure: nlopt failure");
  o = OutcomeOf(42);
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "failure: unknown");
}

TEST(NloptOutcome, ResultCodesBecomeNotes) {
  for (nlopt::result r : {nlopt::SUCCESS, nlopt::STOPVAL_REACHED, nlopt::FTOL_REACHED,
                          nlopt::XTOL_REACHED})
    EXPECT_EQ(ResultNote(r, 100), "") << static_cast<int>(r);
  ExpectOneLine(ResultNote(nlopt::MAXEVAL_REACHED, 100), "stopped at max_evaluations = 100");
  ExpectOneLine(ResultNote(nlopt::MAXTIME_REACHED, 100), "stopped at the time limit");
  ExpectOneLine(ResultNote(nlopt::FAILURE, 100), "failure");
  ExpectOneLine(ResultNote(nlopt::INVALID_ARGS, 100), "invalid arguments");
  ExpectOneLine(ResultNote(nlopt::OUT_OF_MEMORY, 100), "out of memory");
  ExpectOneLine(ResultNote(nlopt::ROUNDOFF_LIMITED, 100), "roundoff-limited");
  ExpectOneLine(ResultNote(nlopt::FORCED_STOP, 100), "forced stop");
}

double Sphere(unsigned n, const double* x, double*, void*) {
  double s = 0.0;
  for (unsigned i = 0; i < n; ++i) s += (x[i] - 0.25) * (x[i] - 0.25);
  return s;
}

double ThrowsBadAlloc(unsigned, const double*, double*, void*) { throw std::bad_alloc(); }

double StopsItself(unsigned, const double*, double*, void* data) {
  static_cast<nlopt::opt*>(data)->force_stop();
  return 1.0;
}

TEST(NloptOutcome, RealNloptRunsAreGuarded) {
  std::vector<double> x(2, 0.0);
  // Converges: no note.
  RunOutcome o = Guarded(
      [&] {
        nlopt::opt opt(nlopt::LN_BOBYQA, 2);
        opt.set_lower_bounds(-1.0);
        opt.set_upper_bounds(1.0);
        opt.set_min_objective(Sphere, nullptr);
        opt.set_xtol_rel(1e-10);
        double f = 0.0;
        return opt.optimize(x, f);
      },
      1000);
  EXPECT_TRUE(o.usable);
  EXPECT_EQ(o.note, "");
  EXPECT_NEAR(x[0], 0.25, 1e-8);
  // Evaluation limit.
  x.assign(2, 0.0);
  o = Guarded(
      [&] {
        nlopt::opt opt(nlopt::LN_BOBYQA, 2);
        opt.set_lower_bounds(-1.0);
        opt.set_upper_bounds(1.0);
        opt.set_min_objective(Sphere, nullptr);
        opt.set_xtol_rel(1e-14);
        opt.set_maxeval(6);
        double f = 0.0;
        return opt.optimize(x, f);
      },
      6);
  EXPECT_TRUE(o.usable);
  EXPECT_TRUE(o.budget_spent);
  ExpectOneLine(o.note, "stopped at max_evaluations = 6");
  // Lower bound above the upper bound: NLopt throws invalid_argument.
  o = Guarded(
      [&] {
        nlopt::opt opt(nlopt::LN_BOBYQA, 2);
        opt.set_lower_bounds(1.0);
        opt.set_upper_bounds(-1.0);
        opt.set_min_objective(Sphere, nullptr);
        double f = 0.0;
        return opt.optimize(x, f);
      },
      100);
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "invalid arguments");
  // An exception thrown by the objective is caught by NLopt and rethrown after the run.
  o = Guarded(
      [&] {
        nlopt::opt opt(nlopt::LN_COBYLA, 2);
        opt.set_min_objective(ThrowsBadAlloc, nullptr);
        double f = 0.0;
        return opt.optimize(x, f);
      },
      100);
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "out of memory");
  o = Guarded(
      [&] {
        nlopt::opt opt(nlopt::LN_COBYLA, 2);
        opt.set_min_objective(StopsItself, &opt);
        double f = 0.0;
        return opt.optimize(x, f);
      },
      100);
  EXPECT_FALSE(o.usable);
  ExpectOneLine(o.note, "forced stop");
}

}  // namespace
}  // namespace pelletcal::optimize::internal
