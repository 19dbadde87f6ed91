// Least squares, ANOVA, fit statistics and backward elimination for response surfaces.
//
// Numerical route (docs/statistics.md has the formulas and every choice made here):
//  * the model matrix X (N x p) is equilibrated, X~ = X S^-1 with S = diag(column norms), so
//    the rank test does not depend on the units or scale of a term, then factored by
//    Householder QR with column pivoting, X~ P = Q R;
//  * b = S^-1 R^-1 Q' y; [(X'X)^-1]_jj = |row i of R^-1|^2 / s_j^2 with j = P(i);
//    h_ii = |row i of the thin Q|^2. Nothing ever forms X'X.
#include <gsl/gsl_cdf.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pelletcal/base/format.h"
#include "pelletcal/fit/response_surface.h"

namespace pelletcal::fit {
namespace {

// A pivot |R_ii| at or below this fraction of |R_11| (unit-norm columns) counts as zero.
// Coded designs have condition numbers of order 1-10; a matrix at 1e10 would leave about 6
// significant digits in b, too few for any ANOVA built on it, while exact aliasing (a
// constant factor, duplicated columns) gives ratios of order 1e-16.
constexpr double kRankTolerance = 1e-10;
// A run with 1 - h_ii below this is interpolated by the model: its deleted residual e/(1-h)
// is undefined, and so are PRESS and predicted R^2.
constexpr double kLeverageTolerance = 1e-10;

std::string FormatDouble(double value) { return base::SignificantNumber(value, 6); }

std::vector<std::string> DefaultNames(std::size_t k) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < k; ++i) names.push_back("X" + std::to_string(i + 1));
  return names;
}

// Same repeated multiplication as ResponseSurface::Predict, so fitted values and Predict agree
// to the last bit.
double Monomial(const Term& term, const Eigen::MatrixXd& x, Eigen::Index run) {
  double value = 1.0;
  for (std::size_t i = 0; i < term.powers.size(); ++i)
    for (int q = 0; q < term.powers[i]; ++q) value *= x(run, static_cast<Eigen::Index>(i));
  return value;
}

Eigen::MatrixXd ModelMatrix(const Eigen::MatrixXd& x, const std::vector<Term>& terms) {
  Eigen::MatrixXd m(x.rows(), static_cast<Eigen::Index>(terms.size()));
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (std::size_t t = 0; t < terms.size(); ++t)
      m(r, static_cast<Eigen::Index>(t)) = Monomial(terms[t], x, r);
  return m;
}

// Upper tail P(F_{df1, df2} > f). Inputs GSL would reject are answered here, so no GSL error
// handler (which aborts by default) can ever be reached.
double FUpperTail(double f, int df1, int df2) {
  if (std::isnan(f) || df1 <= 0 || df2 <= 0) return kNaN;
  if (std::isinf(f)) return 0.0;
  if (f <= 0.0) return 1.0;
  return gsl_cdf_fdist_Q(f, df1, df2);
}

double TwoSidedT(double t, int df) {
  if (std::isnan(t) || df <= 0) return kNaN;
  if (std::isinf(t)) return 0.0;
  return 2.0 * gsl_cdf_tdist_Q(std::abs(t), df);
}

// Groups runs whose coded coordinates all agree within `tolerance` (greedy, against the first
// run of each group). Returns the group of each run and sets *num_groups.
std::vector<int> GroupReplicates(const Eigen::MatrixXd& x, double tolerance, int* num_groups) {
  std::vector<int> group(static_cast<std::size_t>(x.rows()), -1);
  std::vector<Eigen::Index> leaders;
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    for (std::size_t g = 0; g < leaders.size(); ++g) {
      if ((x.row(r) - x.row(leaders[g])).cwiseAbs().maxCoeff() < tolerance) {
        group[static_cast<std::size_t>(r)] = static_cast<int>(g);
        break;
      }
    }
    if (group[static_cast<std::size_t>(r)] < 0) {
      group[static_cast<std::size_t>(r)] = static_cast<int>(leaders.size());
      leaders.push_back(r);
    }
  }
  *num_groups = static_cast<int>(leaders.size());
  return group;
}

// Pure-error sum of squares about the group means. A group whose responses are all equal
// contributes exactly zero (a deterministic simulator), not the round-off of its mean.
double PureErrorSs(const Eigen::VectorXd& y, const std::vector<int>& group, int num_groups) {
  std::vector<double> sum(static_cast<std::size_t>(num_groups), 0.0);
  std::vector<int> count(static_cast<std::size_t>(num_groups), 0);
  std::vector<double> first(static_cast<std::size_t>(num_groups), kNaN);
  std::vector<bool> all_equal(static_cast<std::size_t>(num_groups), true);
  for (std::size_t r = 0; r < group.size(); ++r) {
    const auto g = static_cast<std::size_t>(group[r]);
    const double v = y[static_cast<Eigen::Index>(r)];
    if (count[g] == 0) first[g] = v;
    if (v != first[g]) all_equal[g] = false;
    sum[g] += v;
    ++count[g];
  }
  double ss = 0.0;
  for (std::size_t r = 0; r < group.size(); ++r) {
    const auto g = static_cast<std::size_t>(group[r]);
    if (all_equal[g]) continue;
    const double d = y[static_cast<Eigen::Index>(r)] - sum[g] / count[g];
    ss += d * d;
  }
  return ss;
}

// Diagonal of (A'A)^-1 from a pivoted QR of A (full column rank), in A's column order.
Eigen::VectorXd InverseGramDiagonal(const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr) {
  const Eigen::Index p = qr.cols();
  const Eigen::MatrixXd r_inv = qr.matrixR()
                                    .topLeftCorner(p, p)
                                    .triangularView<Eigen::Upper>()
                                    .solve(Eigen::MatrixXd::Identity(p, p));
  Eigen::VectorXd diag(p);
  for (Eigen::Index i = 0; i < p; ++i) diag[qr.colsPermutation().indices()[i]] = r_inv.row(i).squaredNorm();
  return diag;
}

// Names the terms that make a model matrix rank deficient: terms are taken in model order
// (lower order first) and a term whose column lies in the span of the columns already kept is
// reported with the kept terms it is a combination of.
std::string DescribeAliasing(const Eigen::MatrixXd& scaled, const std::vector<Term>& terms,
                             const std::vector<std::string>& names) {
  std::vector<std::string> parts;
  std::vector<Eigen::Index> kept;
  for (Eigen::Index j = 0; j < scaled.cols(); ++j) {
    const std::string name = terms[static_cast<std::size_t>(j)].Name(names);
    if (!(scaled.col(j).norm() > 0.0)) {
      parts.push_back(name + " is zero on every run");
      continue;
    }
    Eigen::MatrixXd trial(scaled.rows(), static_cast<Eigen::Index>(kept.size()) + 1);
    for (std::size_t c = 0; c < kept.size(); ++c) trial.col(static_cast<Eigen::Index>(c)) = scaled.col(kept[c]);
    trial.col(trial.cols() - 1) = scaled.col(j);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(trial);
    qr.setThreshold(kRankTolerance);
    if (qr.rank() == trial.cols()) {
      kept.push_back(j);
      continue;
    }
    const Eigen::MatrixXd base = trial.leftCols(trial.cols() - 1);
    const Eigen::VectorXd c = base.colPivHouseholderQr().solve(scaled.col(j));
    const double largest = c.cwiseAbs().maxCoeff();
    std::string with;
    for (Eigen::Index i = 0; i < c.size(); ++i) {
      if (std::abs(c[i]) <= 1e-8 * largest) continue;
      if (!with.empty()) with += ", ";
      with += terms[static_cast<std::size_t>(kept[static_cast<std::size_t>(i)])].Name(names);
    }
    parts.push_back(name + " is aliased with " + with);
  }
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : "; ") + part;
  return text.empty() ? "the aliased terms could not be attributed" : text;
}

struct RunData {
  const Eigen::MatrixXd& x;
  const Eigen::VectorXd& y;
  std::vector<int> group;  // replicate group of each run
  int num_groups = 0;
};

// One least-squares fit and its full report for a fixed term set.
FitReport FitTerms(const RunData& data, const std::vector<std::string>& names,
                   const std::string& response_name, const std::vector<Term>& terms,
                   const FitOptions& options) {
  FitReport report;
  report.response_name = response_name;
  report.model.factor_names = names;
  report.model.terms = terms;
  const Eigen::Index n = data.x.rows();
  const auto p = static_cast<Eigen::Index>(terms.size());
  report.num_runs = static_cast<int>(n);
  report.absorbed_df = options.absorbed_df;
  report.x_coded = data.x;
  report.y = data.y;

  if (n <= p + options.absorbed_df) {
    report.status = FitStatus::kTooFewRuns;
    report.message = std::to_string(n) + " runs for " + std::to_string(p) + " model terms: " +
                     (n < p ? "fewer runs than terms" : "no residual degree of freedom") + ".";
    return report;
  }

  const Eigen::MatrixXd xm = ModelMatrix(data.x, terms);
  const Eigen::VectorXd scale = xm.colwise().norm().transpose();
  Eigen::MatrixXd scaled = xm;
  for (Eigen::Index j = 0; j < p; ++j)
    if (scale[j] > 0.0) scaled.col(j) /= scale[j];  // a zero column stays zero: a zero pivot
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(scaled);
  qr.setThreshold(kRankTolerance);
  report.rank = static_cast<int>(qr.rank());
  if (report.rank < p) {
    report.status = FitStatus::kRankDeficient;
    report.message = "Model matrix has rank " + std::to_string(report.rank) + " for " +
                     std::to_string(p) + " terms: " + DescribeAliasing(scaled, terms, names) + ".";
    return report;
  }

  // Coefficients, fitted values, leverages and the diagonal of (X'X)^-1.
  const Eigen::VectorXd b = qr.solve(data.y).cwiseQuotient(scale);
  const Eigen::MatrixXd thin_q = qr.householderQ() * Eigen::MatrixXd::Identity(n, p);
  const Eigen::VectorXd inv_gram = InverseGramDiagonal(qr).cwiseQuotient(scale.cwiseAbs2());
  report.model.coefficients = b;
  report.fitted = xm * b;
  report.residuals = data.y - report.fitted;
  report.leverage = thin_q.rowwise().squaredNorm().transpose();

  const int absorbed = options.absorbed_df;
  const int df_e = static_cast<int>(n - p) - absorbed;
  const int df_m = static_cast<int>(p) - 1;
  const double mean = data.y.mean();
  const double sse = report.residuals.squaredNorm();
  const double sst = (data.y.array() - mean).matrix().squaredNorm();
  // Explained SS from the fitted values rather than SST - SSE: the identity SST = SSM + SSE
  // then checks the fit instead of holding by construction.
  const double ssm = (report.fitted.array() - mean).matrix().squaredNorm();
  const double mse = sse / df_e;

  // Coefficient table. Column VIFs: diagonal of the inverse correlation matrix of the
  // non-intercept columns, again through a pivoted QR of the centred, unit-norm columns.
  std::vector<Eigen::Index> slopes;
  for (Eigen::Index j = 0; j < p; ++j)
    if (!terms[static_cast<std::size_t>(j)].IsIntercept()) slopes.push_back(j);
  Eigen::VectorXd vif = Eigen::VectorXd::Constant(p, kNaN);
  if (!slopes.empty()) {
    Eigen::MatrixXd z(n, static_cast<Eigen::Index>(slopes.size()));
    bool usable = true;
    for (std::size_t c = 0; c < slopes.size(); ++c) {
      Eigen::VectorXd col = xm.col(slopes[c]);
      col.array() -= col.mean();
      const double norm = col.norm();
      if (!(norm > 0.0)) usable = false;
      z.col(static_cast<Eigen::Index>(c)) = norm > 0.0 ? Eigen::VectorXd(col / norm) : col;
    }
    if (usable) {
      Eigen::ColPivHouseholderQR<Eigen::MatrixXd> zqr(z);
      zqr.setThreshold(kRankTolerance);
      if (zqr.rank() == z.cols()) {
        const Eigen::VectorXd d = InverseGramDiagonal(zqr);
        for (std::size_t c = 0; c < slopes.size(); ++c) vif[slopes[c]] = d[static_cast<Eigen::Index>(c)];
      }
    }
  }
  const double confidence = options.confidence;
  const double t_crit = gsl_cdf_tdist_Pinv(0.5 * (1.0 + confidence), df_e);
  for (Eigen::Index j = 0; j < p; ++j) {
    Coefficient c;
    c.term = terms[static_cast<std::size_t>(j)].Name(names);
    c.estimate = b[j];
    c.std_error = std::sqrt(mse * inv_gram[j]);
    c.ci_low = b[j] - t_crit * c.std_error;
    c.ci_high = b[j] + t_crit * c.std_error;
    c.t = b[j] / c.std_error;
    c.p = TwoSidedT(c.t, df_e);
    c.vif = vif[j];
    report.coefficients.push_back(c);
  }

  // ANOVA. Divisions follow IEEE rules on purpose: x/0 = inf (p = 0), 0/0 = NaN (p = NaN).
  auto test_row = [&](std::string source, double ss, int df) {
    AnovaRow row;
    row.source = std::move(source);
    row.ss = ss;
    row.df = df;
    if (df > 0) {
      row.ms = ss / df;
      row.f = row.ms / mse;
      row.p = FUpperTail(row.f, df, df_e);
    }
    return row;
  };
  report.anova.push_back(test_row("Model", ssm, df_m));
  for (Eigen::Index j = 0; j < p; ++j) {
    if (terms[static_cast<std::size_t>(j)].IsIntercept()) continue;
    report.anova.push_back(test_row(report.coefficients[static_cast<std::size_t>(j)].term,
                                    b[j] * b[j] / inv_gram[j], 1));
  }
  AnovaRow residual;
  residual.source = "Residual";
  residual.ss = sse;
  residual.df = df_e;
  residual.ms = mse;
  report.anova.push_back(residual);

  const int df_pe = static_cast<int>(n) - data.num_groups - absorbed;
  const int df_lof = data.num_groups - static_cast<int>(p);
  if (df_pe > 0 && df_lof >= 0) {
    const double ss_pe = PureErrorSs(data.y, data.group, data.num_groups);
    const double ms_pe = ss_pe / df_pe;
    AnovaRow lof;
    lof.source = "Lack of Fit";
    // SSE >= SS_PE exactly (the cell-means model contains the fitted one). A difference at
    // round-off level (residuals below 1e-12 of the largest |y|) is zero lack of fit: without
    // this, a model that interpolates a deterministic simulator's distinct points would show
    // F_LOF = inf from round-off alone.
    const double round_off_ss = static_cast<double>(n) * std::pow(1e-12 * data.y.cwiseAbs().maxCoeff(), 2);
    lof.ss = sse - ss_pe > round_off_ss ? sse - ss_pe : 0.0;
    lof.df = df_lof;
    if (df_lof > 0) {
      lof.ms = lof.ss / df_lof;
      lof.f = lof.ms / ms_pe;
      lof.p = FUpperTail(lof.f, df_lof, df_pe);
    }
    AnovaRow pe;
    pe.source = "Pure Error";
    pe.ss = ss_pe;
    pe.df = df_pe;
    pe.ms = ms_pe;
    report.anova.push_back(lof);
    report.anova.push_back(pe);
  }
  AnovaRow total;
  total.source = "Cor Total";
  total.ss = sst;
  total.df = static_cast<int>(n) - 1 - absorbed;
  report.anova.push_back(total);

  // Fit statistics.
  FitStatistics& s = report.statistics;
  s.std_dev = std::sqrt(mse);
  s.mean = mean;
  s.cv_percent = mean != 0.0 ? 100.0 * s.std_dev / mean : kNaN;
  s.r2 = sst > 0.0 ? 1.0 - sse / sst : kNaN;
  s.adj_r2 = sst > 0.0 ? 1.0 - mse / (sst / static_cast<double>(n - 1 - absorbed)) : kNaN;
  double press = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double one_minus_h = 1.0 - report.leverage[i];
    if (one_minus_h < kLeverageTolerance) {
      press = kNaN;
      break;
    }
    const double deleted = report.residuals[i] / one_minus_h;
    press += deleted * deleted;
  }
  s.press = press;
  s.pred_r2 = sst > 0.0 ? 1.0 - press / sst : kNaN;
  const double range = report.fitted.maxCoeff() - report.fitted.minCoeff();
  s.adeq_precision = range / std::sqrt(static_cast<double>(p) * mse / static_cast<double>(n));

  report.status = FitStatus::kOk;
  report.message = "Fitted " + std::to_string(p) + " terms to " + std::to_string(n) +
                   " runs: R^2 " + FormatDouble(s.r2) + ", residual df " + std::to_string(df_e) + ".";
  return report;
}

template <class Derived>
bool HasNonFinite(const Eigen::DenseBase<Derived>& m, Eigen::Index* row, Eigen::Index* col) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) {
        *row = r;
        *col = c;
        return true;
      }
  return false;
}

FitReport InvalidInput(std::string message, const std::string& response_name) {
  FitReport report;
  report.status = FitStatus::kInvalidInput;
  report.message = std::move(message);
  report.response_name = response_name;
  return report;
}

}  // namespace

bool FitOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (order != ModelOrder::kLinear && order != ModelOrder::kTwoFactorInteraction &&
      order != ModelOrder::kQuadratic)
    return fail("FitOptions::order = " + std::to_string(static_cast<int>(order)) +
                " is not a ModelOrder value.");
  if (!(elimination_p > 0.0 && elimination_p < 1.0))
    return fail("FitOptions::elimination_p = " + FormatDouble(elimination_p) +
                " must lie in (0, 1).");
  if (!(confidence > 0.0 && confidence < 1.0))
    return fail("FitOptions::confidence = " + FormatDouble(confidence) + " must lie in (0, 1).");
  if (absorbed_df < 0)
    return fail("FitOptions::absorbed_df = " + std::to_string(absorbed_df) + " must be >= 0.");
  if (!(replicate_tolerance >= 0.0 && std::isfinite(replicate_tolerance)))
    return fail("FitOptions::replicate_tolerance = " + FormatDouble(replicate_tolerance) +
                " must be finite and >= 0.");
  return true;
}

std::string AnovaRow::Significance() const {
  if (p < 0.01) return "**";
  if (p < 0.05) return "*";
  return "";
}

const AnovaRow* FitReport::Row(const std::string& source) const {
  for (const AnovaRow& row : anova)
    if (row.source == source) return &row;
  return nullptr;
}

FitReport FitResponseSurface(const Eigen::MatrixXd& x_coded, const Eigen::VectorXd& y,
                             const std::vector<std::string>& factor_names,
                             const std::string& response_name, const FitOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return InvalidInput(error, response_name);
  if (x_coded.cols() < 1 || x_coded.rows() < 1)
    return InvalidInput("x_coded is " + std::to_string(x_coded.rows()) + " x " +
                            std::to_string(x_coded.cols()) + ": need at least one run and one factor.",
                        response_name);
  if (x_coded.rows() != y.size())
    return InvalidInput("x_coded has " + std::to_string(x_coded.rows()) + " rows but y has " +
                            std::to_string(y.size()) + " values.",
                        response_name);
  const auto k = static_cast<std::size_t>(x_coded.cols());
  if (!factor_names.empty() && factor_names.size() != k)
    return InvalidInput(std::to_string(factor_names.size()) + " factor names for " +
                            std::to_string(k) + " factors.",
                        response_name);
  Eigen::Index bad_row = 0, bad_col = 0;
  if (HasNonFinite(x_coded, &bad_row, &bad_col))
    return InvalidInput("x_coded(" + std::to_string(bad_row) + ", " + std::to_string(bad_col) +
                            ") = " + FormatDouble(x_coded(bad_row, bad_col)) + " is not finite.",
                        response_name);
  if (HasNonFinite(y, &bad_row, &bad_col))
    return InvalidInput("y[" + std::to_string(bad_row) + "] = " + FormatDouble(y[bad_row]) +
                            " is not finite.",
                        response_name);

  const std::vector<std::string> names = factor_names.empty() ? DefaultNames(k) : factor_names;
  RunData data{x_coded, y, {}, 0};
  data.group = GroupReplicates(x_coded, options.replicate_tolerance, &data.num_groups);

  std::vector<Term> terms = ModelTerms(static_cast<int>(k), options.order);
  FitReport report = FitTerms(data, names, response_name, terms, options);
  if (!options.backward_elimination) return report;

  std::vector<std::string> removed;
  while (report.ok()) {
    // Candidates: non-intercept terms that no other remaining term contains. Ties go to the
    // later (higher-order) term.
    std::size_t worst = terms.size();
    double worst_p = -1.0;
    for (std::size_t t = terms.size(); t-- > 0;) {
      if (terms[t].IsIntercept()) continue;
      bool parent = false;
      for (std::size_t o = 0; o < terms.size() && !parent; ++o)
        parent = o != t && terms[o].Contains(terms[t]);
      if (parent) continue;
      const double pt = report.coefficients[t].p;
      if (pt > worst_p) {
        worst_p = pt;
        worst = t;
      }
    }
    if (worst == terms.size() || !(worst_p > options.elimination_p)) break;
    removed.push_back(report.coefficients[worst].term);
    terms.erase(terms.begin() + static_cast<std::ptrdiff_t>(worst));
    report = FitTerms(data, names, response_name, terms, options);
  }
  report.removed_terms = removed;
  if (report.ok() && !removed.empty()) {
    std::string list;
    for (const std::string& r : removed) list += (list.empty() ? "" : ", ") + r;
    report.message += " Removed by backward elimination (p > " + FormatDouble(options.elimination_p) +
                      "): " + list + ".";
  }
  return report;
}

std::string FitStatusName(FitStatus status) {
  switch (status) {
    case FitStatus::kNotRun: return "not_run";
    case FitStatus::kOk: return "ok";
    case FitStatus::kInvalidInput: return "invalid_input";
    case FitStatus::kTooFewRuns: return "too_few_runs";
    case FitStatus::kRankDeficient: return "rank_deficient";
  }
  return "unknown";
}

}  // namespace pelletcal::fit
