// The Levenberg-Marquardt solver of include/juggler/nls (docs/nls.md) on a Python
// residual, in the juggler Python module (docs/python.md): r(x) a Python callable of a
// NumPy vector, its Jacobian a Python callable or central differences. The solver is
// the library's own (dynamic sizes, nls/residual_function.h); a residual that raises or
// returns the wrong shape ends the solve and the error is re-raised in Python.
#include "bindings.h"

#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>

#include <juggler/nls/levenberg_marquardt.h>

namespace juggler::python {
namespace {

/// The most Levenberg-Marquardt iterations one least_squares call runs (each calls the
/// Python residual at least once): docs/bad_input.md.
constexpr int kMaxPythonLmIterations = 100000;

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using nls::CovarianceOptions;
using nls::CovarianceStatus;
using nls::LmOptions;
using nls::LmStatus;
using nls::LmSummary;

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// r(x) through a Python callable. Sizes are dynamic (NumParameters, NumResiduals). The
/// first error (a Python exception, a wrong shape) is kept in `error`; every later call
/// then fails at once, and the binding re-raises it after the solve.
struct PyResidual {
  static constexpr int NUM_PARAMETERS = Eigen::Dynamic;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  py::function fun;
  int n = 0, m = 0;
  std::exception_ptr* error = nullptr;
  long* calls = nullptr;  ///< every call of fun (the finite-difference ones included)

  int NumParameters() const { return n; }
  int NumResiduals() const { return m; }

  py::array_t<double> x_array(const double* x) const {
    py::array_t<double> a(n);
    std::copy(x, x + n, a.mutable_data());
    return a;
  }

  bool operator()(const double* x, double* r) const {
    if (*error) return false;
    try {
      ++*calls;
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(fun(x_array(x)));
      if (!a || a.ndim() != 1 || a.shape(0) != m)
        throw std::invalid_argument("least_squares: fun returned " +
                                    (a ? "shape " + shape_text(a) : std::string("a non-numeric value")) +
                                    ": expected a vector of shape (" + std::to_string(m) +
                                    ",) (the residual count of fun(x0))");
      std::copy(a.data(), a.data() + m, r);
      return true;
    } catch (...) {
      *error = std::current_exception();
      return false;
    }
  }
};

/// With an analytic Jacobian: jac(x) -> (m, n) array, d r_i / d x_j.
struct PyResidualJacobian : PyResidual {
  py::function jac;
  long* jac_calls = nullptr;  ///< every call of jac
  using PyResidual::operator();
  bool operator()(const double* x, double* r, double* J) const {
    if (!PyResidual::operator()(x, r)) return false;
    if (J == nullptr) return true;
    try {
      ++*jac_calls;
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(jac(x_array(x)));
      if (!a || a.ndim() != 2 || a.shape(0) != m || a.shape(1) != n)
        throw std::invalid_argument("least_squares: jac returned " +
                                    (a ? "shape " + shape_text(a) : std::string("a non-numeric value")) +
                                    ": expected shape (" + std::to_string(m) + ", " + std::to_string(n) +
                                    ") (residuals x parameters)");
      const double* p = a.data();
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) J[i + j * m] = p[i * n + j];
      return true;
    } catch (...) {
      *error = std::current_exception();
      return false;
    }
  }
};

/// What least_squares returns.
struct LmResult {
  VecX x;
  LmSummary summary;
  VecX residuals;
  MatX covariance;
  nls::CovarianceResult covariance_result;
};

nls::LossKind loss_kind(const std::string& s) {
  if (s == "linear" || s == "trivial") return nls::LossKind::kTrivial;
  if (s == "huber") return nls::LossKind::kHuber;
  if (s == "soft_l1") return nls::LossKind::kSoftL1;
  if (s == "cauchy") return nls::LossKind::kCauchy;
  if (s == "arctan") return nls::LossKind::kArctan;
  throw std::invalid_argument("least_squares loss = '" + s +
                              "': expected linear, huber, soft_l1, cauchy or arctan (SciPy's names)");
}

VecX checked_vector(const py::handle& h, const char* what, int expected = -1) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a || a.ndim() != 1)
    throw std::invalid_argument(std::string("least_squares ") + what + ": expected a 1-D array of numbers");
  if (expected >= 0 && a.shape(0) != expected)
    throw std::invalid_argument(std::string("least_squares ") + what + " has " + std::to_string(a.shape(0)) +
                                " entries: expected " + std::to_string(expected) + " (the size of x0)");
  VecX v(a.shape(0));
  std::copy(a.data(), a.data() + a.shape(0), v.data());
  return v;
}

template <typename F>
LmResult solve(const F& f, VecX x, const LmOptions& options, bool bounded, const VecX& lo, const VecX& hi,
               const CovarianceOptions& cov_options, std::exception_ptr& error) {
  nls::LevenbergMarquardt<F> lm(options);
  if (bounded) lm.set_bounds(lo, hi);
  LmResult out;
  out.summary = lm.solve(f, x);
  if (error) std::rethrow_exception(error);
  out.x = x;
  if (nls::usable(out.summary.status)) out.residuals = lm.residuals();
  out.covariance_result = lm.covariance(out.covariance, cov_options);
  if (out.covariance.rows() != x.size())
    out.covariance = MatX::Constant(x.size(), x.size(), std::numeric_limits<double>::quiet_NaN());
  return out;
}

LmResult least_squares(const py::function& fun, const py::object& x0_obj, const py::object& jac,
                       const py::object& bounds, const py::object& loss, double f_scale, int loss_block_size,
                       const py::object& options_obj, const CovarianceOptions& cov_options) {
  LmOptions options = options_obj.is_none() ? LmOptions() : options_obj.cast<LmOptions>();
  if (!loss.is_none()) {
    options.loss.kind = loss_kind(loss.cast<std::string>());
    options.loss.scale = f_scale;
    options.loss_block_size = loss_block_size;
  }
  options.validate();
  cov_options.validate();
  // Each iteration calls Python at least once: a bounded count (docs/bad_input.md).
  if (options.max_iterations > kMaxPythonLmIterations)
    throw std::invalid_argument("LmOptions.max_iterations = " + std::to_string(options.max_iterations) +
                                ": expected at most " + std::to_string(kMaxPythonLmIterations) +
                                " in least_squares (docs/bad_input.md)");
  const VecX x0 = checked_vector(x0_obj, "x0");
  if (x0.size() == 0) throw std::invalid_argument("least_squares x0 is empty: expected at least one parameter");
  for (Eigen::Index j = 0; j < x0.size(); ++j)
    if (!std::isfinite(x0[j]))
      throw std::invalid_argument("least_squares x0[" + std::to_string(j) + "] = " + std::to_string(x0[j]) +
                                  ": expected finite start values");
  const int n = static_cast<int>(x0.size());
  VecX lo, hi;
  const bool bounded = !bounds.is_none();
  if (bounded) {
    const auto t = bounds.cast<py::sequence>();
    if (t.size() != 2) throw std::invalid_argument("least_squares bounds: expected (lower, upper)");
    lo = checked_vector(t[0], "bounds[0] (lower)", n);
    hi = checked_vector(t[1], "bounds[1] (upper)", n);
    for (int j = 0; j < n; ++j) {
      if (std::isnan(lo[j]) || std::isnan(hi[j]) || lo[j] > hi[j])
        throw std::invalid_argument("least_squares bounds[" + std::to_string(j) + "] = [" + std::to_string(lo[j]) +
                                    ", " + std::to_string(hi[j]) + "]: expected lower <= upper, not NaN");
      // As SciPy: a start outside the bounds is refused, not silently projected.
      if (x0[j] < lo[j] || x0[j] > hi[j])
        throw std::invalid_argument("least_squares x0[" + std::to_string(j) + "] = " + std::to_string(x0[j]) +
                                    " is outside its bounds [" + std::to_string(lo[j]) + ", " + std::to_string(hi[j]) +
                                    "]: x0 is infeasible");
    }
  }
  // The residual count: one evaluation at x0 (its error, if any, raised as is).
  const auto r0 = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(
      fun(py::array_t<double>(n, x0.data())));
  if (!r0 || r0.ndim() != 1 || r0.shape(0) < 1)
    throw std::invalid_argument("least_squares: fun(x0) returned " +
                                (r0 ? "shape " + shape_text(r0) : std::string("a non-numeric value")) +
                                ": expected a non-empty 1-D array of residuals");
  const int m = static_cast<int>(r0.shape(0));
  if (m % options.loss_block_size != 0)
    throw std::invalid_argument("least_squares loss_block_size = " + std::to_string(options.loss_block_size) +
                                ": expected a divisor of the residual count " + std::to_string(m));
  std::exception_ptr error;
  // The counts the result reports are the calls Python saw: fun(x0) above, every residual
  // (the finite-difference ones included, as SciPy's method='lm' counts them) and every jac.
  long calls = 1, jac_calls = 0;
  LmResult out;
  if (jac.is_none()) {
    PyResidual f{fun, n, m, &error, &calls};
    options.jacobian = nls::JacobianMode::kCentralDifference;
    out = solve(f, x0, options, bounded, lo, hi, cov_options, error);
  } else {
    PyResidualJacobian f;
    f.fun = fun;
    f.n = n;
    f.m = m;
    f.error = &error;
    f.calls = &calls;
    f.jac = jac.cast<py::function>();
    f.jac_calls = &jac_calls;
    if (options.jacobian == nls::JacobianMode::kAutomatic) options.jacobian = nls::JacobianMode::kAnalytic;
    out = solve(f, x0, options, bounded, lo, hi, cov_options, error);
  }
  out.summary.residual_evaluations = static_cast<int>(calls);
  if (!jac.is_none()) out.summary.jacobian_evaluations = static_cast<int>(jac_calls);
  return out;
}

}  // namespace

void bind_nls(py::module_& m) {
  status_enum(m, "LmStatus", "Why a least-squares solve stopped (juggler::nls::LmStatus, docs/nls.md).",
              nls::kLmStatusNames);
  status_enum(m, "CovarianceStatus", "Outcome of the covariance at a solution (juggler::nls::CovarianceStatus).",
              nls::kCovarianceStatusNames);
  py::enum_<nls::LmCriterion>(m, "LmCriterion", "Which convergence criterion a solve met (not a status).")
      .value("none", nls::LmCriterion::kNone)
      .value("gradient", nls::LmCriterion::kGradient)
      .value("function", nls::LmCriterion::kFunction)
      .value("step", nls::LmCriterion::kStep);
  py::enum_<nls::JacobianMode>(m, "JacobianMode")
      .value("automatic", nls::JacobianMode::kAutomatic)
      .value("analytic", nls::JacobianMode::kAnalytic)
      .value("central_difference", nls::JacobianMode::kCentralDifference);
  py::enum_<nls::LmScaling>(m, "LmScaling", "Damping scale D: Marquardt (running max of column norms), Jacobi, none.")
      .value("marquardt", nls::LmScaling::kMarquardt)
      .value("jacobi", nls::LmScaling::kJacobi)
      .value("none", nls::LmScaling::kNone);

  py::class_<LmOptions>(m, "LmOptions", "Options of the Levenberg-Marquardt solver (nls/lm_options.h, docs/nls.md).")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_readwrite("max_iterations", &LmOptions::max_iterations, "in [1, 100000] in least_squares (default 500)")
      .def_readwrite("function_tolerance", &LmOptions::function_tolerance,
                     "predicted relative cost reduction, in [0, 1) (1e-12)")
      .def_readwrite("gradient_tolerance", &LmOptions::gradient_tolerance,
                     "cosine of the residual and each Jacobian column, in [0, 1) (1e-14)")
      .def_readwrite("step_tolerance", &LmOptions::step_tolerance, "relative Gauss-Newton step, in [0, 1) (1e-10)")
      .def_readwrite("initial_damping", &LmOptions::initial_damping, "lambda relative to D^2, in (0, 1e16]")
      .def_readwrite("scaling", &LmOptions::scaling, "LmScaling: Marquardt's scale-invariant damping (default) or none")
      .def_readwrite("geodesic_acceleration", &LmOptions::geodesic_acceleration, "Geodesic acceleration (Transtrum & Sethna 2012): one extra residual evaluation for a second-order correction a of the step d, in the iterations where the linear model has just done poorly (start, after a rejected step or a gain ratio below 0.25); the corrected step d + a/2 is tried when 2|D a| / |D d| <= geodesic_max_ratio.")
      .def_readwrite("central_difference_step", &LmOptions::central_difference_step,
                     "relative step h_j = step * max(|x_j|, 1), in (0, 0.1]")
      .def("validate", &LmOptions::validate, "Raises ValueError naming the bad field.");
  py::class_<CovarianceOptions>(m, "CovarianceOptions", "How least_squares computes the covariance.")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_readwrite("scale_by_residual_variance", &CovarianceOptions::scale_by_residual_variance,
                     "s2 (J^T J)^-1 with s2 = 2 cost / (m - n); False: (J^T J)^-1")
      .def_readwrite("allow_pseudo_inverse", &CovarianceOptions::allow_pseudo_inverse, "On rank deficiency, return the pseudo-inverse (status kPseudoInverse) instead of kRankDeficient and a NaN matrix.")
      .def_readwrite("rank_tolerance", &CovarianceOptions::rank_tolerance,
                     "relative singular value counted as zero, in (0, 1) (1e-10; ~1e-6 with finite differences)");

  py::class_<LmResult>(m, "LmResult", "Outcome of least_squares; x in the units of x0.")
      .def_readonly("x", &LmResult::x, "the returned parameters (the best point when usable)")
      .def_property_readonly("status", [](const LmResult& r) { return r.summary.status; }, "LmStatus of the solve (0 ok, > 0 usable but degraded, < 0 failure)")
      .def_property_readonly("success", [](const LmResult& r) { return nls::is_ok(r.summary.status); },
                             "a convergence criterion was met (status ok; converged_by says which)")
      .def_property_readonly("converged_by", [](const LmResult& r) { return r.summary.converged_by; },
                             "the convergence criterion met (LmCriterion; none unless status is ok)")
      .def_property_readonly("cost", [](const LmResult& r) { return r.summary.final_cost; },
                             "1/2 sum rho(|r_b(x)|^2) (1/2 |r(x)|^2 without a loss)")
      .def_property_readonly("initial_cost", [](const LmResult& r) { return r.summary.initial_cost; }, "1/2 sum rho(|r_b(x0)|^2): the cost at x0")
      .def_readonly("fun", &LmResult::residuals, "r(x) at the returned x (before any loss)")
      .def_property_readonly("iterations", [](const LmResult& r) { return r.summary.iterations; }, "steps computed and tried")
      .def_property_readonly("accepted_steps", [](const LmResult& r) { return r.summary.accepted_steps; }, "steps that reduced the cost")
      .def_property_readonly("residual_evaluations", [](const LmResult& r) { return r.summary.residual_evaluations; },
                             "every call of fun, fun(x0) and the finite-difference ones included (SciPy "
                             "method='lm''s nfev)")
      .def_property_readonly("jacobian_evaluations", [](const LmResult& r) { return r.summary.jacobian_evaluations; },
                             "every call of jac; with jac=None, the Jacobians approximated (2n calls of fun each)")
      .def_property_readonly("gradient_max_norm", [](const LmResult& r) { return r.summary.gradient_max_norm; }, "|grad cost|_inf at x (free variables)")
      .def_property_readonly("solve_time_s", [](const LmResult& r) { return r.summary.solve_time_s; }, "wall time of the solve (s)")
      .def_readonly("covariance", &LmResult::covariance,
                    "n x n s2 (J^T J)^-1 at x (NaN unless covariance_status is usable)")
      .def_property_readonly("covariance_status", [](const LmResult& r) { return r.covariance_result.status; }, "CovarianceStatus of covariance")
      .def_property_readonly("rank", [](const LmResult& r) { return r.covariance_result.rank; }, "numerical rank of the Jacobian at x")
      .def_property_readonly("residual_variance",
                             [](const LmResult& r) { return r.covariance_result.residual_variance; },
                             "s2 = 2 cost / (m - n)");

  // The arguments that take several forms (x0 any 1-D sequence of numbers, jac a callable
  // or None ...) are py::objects: the signature is written by hand, with their types.
  py::options hand_signature;
  hand_signature.disable_function_signatures();
  m.def("least_squares", &least_squares, py::arg("fun"), py::arg("x0"), py::arg("jac") = py::none(),
        py::arg("bounds") = py::none(), py::arg("loss") = py::none(), py::arg("f_scale") = 1.0,
        py::arg("loss_block_size") = 1, py::arg("options") = py::none(),
        py::arg_v("covariance", CovarianceOptions(), "CovarianceOptions()"),
        "least_squares(fun: Callable[[numpy.ndarray], numpy.ndarray], x0: array_like (n,), "
        "jac: Optional[Callable[[numpy.ndarray], numpy.ndarray]] = None, "
        "bounds: Optional[Tuple[array_like, array_like]] = None, loss: Optional[str] = None, "
        "f_scale: float = 1.0, loss_block_size: int = 1, options: Optional[LmOptions] = None, "
        "covariance: CovarianceOptions = CovarianceOptions()) -> LmResult\n\n"
        "Minimise 1/2 sum_b rho(|r_b(x)|^2) with the library's Levenberg-Marquardt (docs/nls.md).\n"
        "fun(x) -> residuals (m,) for x (n,) (any units: the damping is scale invariant); jac(x) -> (m, n) "
        "d r_i / d x_j, or None for central differences (2n evaluations per Jacobian). bounds = (lower, upper), "
        "(n,) each (+-inf allowed). loss: linear, huber, soft_l1, cauchy, arctan with scale f_scale (SciPy's "
        "definitions) on blocks of loss_block_size residuals (None: options.loss). fun(x0) is called once "
        "first for m. Returns LmResult (x, cost, status, iterations, covariance). ValueError on bad input or "
        "options (the C++ messages); an exception raised by fun or jac, or a wrong shape (ValueError), is "
        "re-raised. The GIL is held (each evaluation is Python).");
}

}  // namespace juggler::python
