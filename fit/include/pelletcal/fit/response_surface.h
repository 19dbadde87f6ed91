// Second-order response-surface regression with a Design-Expert style ANOVA.
//
// Model y = b0 + sum b_i X_i + sum_{i<j} b_ij X_i X_j + sum b_ii X_i^2 + e, solved by
// Householder QR with column pivoting (never the normal equations). A design whose model
// matrix is rank deficient is reported (status kRankDeficient), not silently solved.
//
// ANOVA rows: Model, each term with its partial (Type III) sum of squares
// SS_j = b_j^2 / [(X'X)^-1]_jj, Residual, Lack of Fit, Pure Error (from every set of
// replicated design points, not only centres) and Cor Total. F uses the residual mean square;
// p = P(F_{df, df_E} > F) from GSL. Fit statistics and the coefficient table follow
// Design-Expert (see docs/statistics.md).
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pelletcal::fit {

enum class ModelOrder {
  kLinear,                 // b0 + sum b_i X_i
  kTwoFactorInteraction,   // + sum b_ij X_i X_j
  kQuadratic,              // + sum b_ii X_i^2
};

// A monomial: exponent of each factor (all zero = intercept).
struct Term {
  std::vector<int> powers;
  int Degree() const;
  bool IsIntercept() const { return Degree() == 0; }
  // "Intercept", "X1", "X1*X2", "X1^2" with the given factor names.
  std::string Name(const std::vector<std::string>& factor_names) const;
  // True when `other` divides this term (other's powers <= ours): hierarchy parent.
  bool Contains(const Term& other) const;
};

// Terms in Design-Expert order: intercept, linear, interactions (i<j, lexicographic), squares.
std::vector<Term> ModelTerms(int num_factors, ModelOrder order);

struct FitOptions {
  ModelOrder order = ModelOrder::kQuadratic;
  // Backward elimination: repeatedly drop the least significant term whose p exceeds
  // `elimination_p`, never a term that a remaining higher-order term contains (hierarchy).
  bool backward_elimination = false;
  double elimination_p = 0.1;          // in (0, 1)
  double confidence = 0.95;            // level of the coefficient intervals, in (0, 1)
  // Two design rows are replicates (for pure error) when all coded coordinates differ by
  // less than this.
  double replicate_tolerance = 1e-9;
  // Degrees of freedom the caller spent on `y` before the fit, e.g. the k - 1 block effects
  // of a complete block design subtracted from every run (y_ps - packing mean + grand mean):
  // the fit is then the block model's (its slopes, SS and residual), and these come off the
  // residual, pure-error and total df. 0: an ordinary fit (the ANOVA equals statsmodels').
  int absorbed_df = 0;
  bool IsValid(std::string* error) const;
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Coefficient {
  std::string term;
  double estimate = kNaN;
  double std_error = kNaN;
  double ci_low = kNaN, ci_high = kNaN;  // at FitOptions::confidence
  double t = kNaN, p = kNaN;             // t test of b = 0 on df_E (equals the partial F test)
  double vif = kNaN;                     // NaN for the intercept
};

struct AnovaRow {
  std::string source;  // "Model", a term name, "Residual", "Lack of Fit", "Pure Error", "Cor Total"
  double ss = kNaN;
  int df = 0;
  double ms = kNaN;    // NaN where not defined (Cor Total)
  double f = kNaN;     // NaN where not defined (Residual, Pure Error, Cor Total, or df = 0)
  double p = kNaN;
  std::string Significance() const;  // "**" p < 0.01, "*" p < 0.05, "" otherwise
};

struct FitStatistics {
  double std_dev = kNaN;          // sqrt(MSE)
  double mean = kNaN;             // mean of y
  double cv_percent = kNaN;       // 100 sqrt(MSE) / mean
  double r2 = kNaN, adj_r2 = kNaN, pred_r2 = kNaN;
  double press = kNaN;            // sum (e_i / (1 - h_ii))^2; NaN if some h_ii == 1
  double adeq_precision = kNaN;   // (max yhat - min yhat) / sqrt(p MSE / N)
};

// A fitted polynomial in coded units; cheap to evaluate (used by the optimizer).
struct ResponseSurface {
  std::vector<std::string> factor_names;
  std::vector<Term> terms;
  Eigen::VectorXd coefficients;  // one per term

  double Predict(const Eigen::VectorXd& x_coded) const;
  Eigen::VectorXd Gradient(const Eigen::VectorXd& x_coded) const;
  // "Y = 13.697 + 3.834 * X1 - ..." with `digits` significant digits.
  std::string Equation(const std::string& response_name, int digits = 5) const;
};

enum class FitStatus {
  kNotRun,
  kOk,
  kInvalidInput,    // bad options, sizes, NaN/Inf values
  kTooFewRuns,      // fewer runs than model terms (or no residual degree of freedom)
  kRankDeficient,   // the model matrix does not have full column rank
};

struct FitReport {
  FitStatus status = FitStatus::kNotRun;
  std::string message = "FitResponseSurface was not called.";
  std::string response_name;
  ResponseSurface model;
  int num_runs = 0;
  int rank = 0;                             // numerical rank of the model matrix
  int absorbed_df = 0;                      // FitOptions::absorbed_df: residual df = num_runs - terms - this
  std::vector<Coefficient> coefficients;    // same order as model.terms
  std::vector<AnovaRow> anova;              // Model, terms..., Residual, [Lack of Fit, Pure Error,] Cor Total
  FitStatistics statistics;
  std::vector<std::string> removed_terms;   // by backward elimination, in removal order
  Eigen::VectorXd fitted, residuals, leverage;  // per run
  Eigen::MatrixXd x_coded;                  // the runs (N x k, coded) and ...
  Eigen::VectorXd y;                        // ... their responses, as fitted

  bool ok() const { return status == FitStatus::kOk; }
  const AnovaRow* Row(const std::string& source) const;  // nullptr if absent
};

// Fits `y` (N) on coded factors `x_coded` (N x k).
FitReport FitResponseSurface(const Eigen::MatrixXd& x_coded, const Eigen::VectorXd& y,
                             const std::vector<std::string>& factor_names,
                             const std::string& response_name, const FitOptions& options);

// The same polynomial in actual units x = centre + step * X: returns coefficients for the
// same terms, as functions of x (docs/model.md §7.8, generalised to any term set).
Eigen::VectorXd ToActualCoefficients(const ResponseSurface& model,
                                     const std::vector<double>& centre,
                                     const std::vector<double>& step);
std::string ActualEquation(const ResponseSurface& model, const std::vector<double>& centre,
                           const std::vector<double>& step,
                           const std::vector<std::string>& actual_names,
                           const std::string& response_name, int digits = 5);

std::string FitStatusName(FitStatus status);

}  // namespace pelletcal::fit
