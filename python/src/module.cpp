// The juggler Python module (docs/python.md): the ball (parameters, adaptive
// Dormand-Prince flight, the impact reset map) and the per-impact solver. The scenarios
// are bound in sim_bindings.cpp. Frames and units follow the C++ headers: world frame
// (z up, gravity along -z), SI units (m, m/s, rad/s, s, kg); vectors are NumPy arrays of
// shape (3,), rotations (3, 3).
#include "bindings.h"

#include <optional>

#include <chrono>
#include <cmath>
#include <vector>

#include <juggler/ball/dopri5.h>
#include <juggler/ball/params.h>
#include <juggler/ball/rebound.h>
#include <juggler/batting/impact_solver.h>
#include <juggler/core/version.h>

namespace juggler::python {
namespace {

using ball::BallParams;
using ball::BallState;
using ball::Dopri5Options;
using ball::FlightModel;
using ball::FlightResult;
using ball::FlightStatus;
using ball::ReboundModel;
using ball::ReboundStatus;
using batting::ImpactOptions;
using batting::ImpactPlan;
using batting::ImpactStatus;
using Solver = batting::ImpactSolver<>;

void bind_ball(py::module_& m) {
  status_enum(m, "FlightStatus", "Outcome of a flight integration (juggler::ball::FlightStatus).",
              ball::kFlightStatusNames);
  status_enum(m, "ReboundStatus", "Outcome of the inverse reset map (juggler::ball::ReboundStatus).",
              ball::kReboundStatusNames);
  py::enum_<ball::ErrorNorm>(m, "ErrorNorm", "Error norm of the step-size control.")
      .value("rms", ball::ErrorNorm::kRms)
      .value("max", ball::ErrorNorm::kMax);

  py::class_<BallParams>(m, "BallParams",
                         "Physical parameters of the ball (docs/model.md section 1). Defaults: a table-tennis "
                         "ball in sea-level air. Not checked on construction: validate(), or the functions "
                         "that use them, raise ValueError naming the bad field.")
      .def(py::init([](double mass, double radius, double air_density, double drag_coefficient,
                       double magnus_coefficient, double inertia_ratio) {
             BallParams b;
             b.mass = mass;
             b.radius = radius;
             b.air_density = air_density;
             b.drag_coefficient = drag_coefficient;
             b.magnus_coefficient = magnus_coefficient;
             b.inertia_ratio = inertia_ratio;
             return b;
           }),
           py::arg("mass") = BallParams().mass, py::arg("radius") = BallParams().radius,
           py::arg("air_density") = BallParams().air_density,
           py::arg("drag_coefficient") = BallParams().drag_coefficient,
           py::arg("magnus_coefficient") = BallParams().magnus_coefficient,
           py::arg("inertia_ratio") = BallParams().inertia_ratio,
           "From mass (kg), radius (m), air density (kg/m^3), C_D, C_M and I / (m r^2); the defaults "
           "are a table-tennis ball in sea-level air (not validated here: validate()).")
      .def_readwrite("mass", &BallParams::mass, "kg, > 0")
      .def_readwrite("radius", &BallParams::radius, "m, > 0")
      .def_readwrite("air_density", &BallParams::air_density, "kg/m^3, >= 0 (0: vacuum)")
      .def_readwrite("drag_coefficient", &BallParams::drag_coefficient, "C_D, >= 0")
      .def_readwrite("magnus_coefficient", &BallParams::magnus_coefficient, "C_M, >= 0")
      .def_readwrite("inertia_ratio", &BallParams::inertia_ratio, "I / (m r^2), in (0, 2/3]")
      .def("kd", &BallParams::kd, "Drag coefficient k_d = rho C_D pi r^2 / (2 m), 1/m.")
      .def("kl", &BallParams::kl, "Magnus coefficient k_l = rho C_M pi r^3 / (2 m), m.")
      .def("inertia", &BallParams::inertia, "Moment of inertia about a diameter, kg m^2.")
      .def("validate", &BallParams::validate, "Raises ValueError naming the first non-physical field.")
      .def("__repr__", [](const BallParams& b) {
        return "BallParams(mass=" + std::to_string(b.mass) + ", radius=" + std::to_string(b.radius) + ", ...)";
      });

  py::class_<BallState>(m, "BallState",
                        "Ball state, world frame: position p (m), velocity v (m/s), spin w (rad/s, "
                        "constant in flight).")
      .def(py::init<const Vec3&, const Vec3&, const Vec3&>(), py::arg("position"), py::arg("velocity"),
           py::arg("spin") = Vec3::Zero(),
           "From position (m), velocity (m/s) and spin (rad/s, default 0), 3 numbers each (not checked "
           "for finiteness: is_finite(); the functions that use a state report a non-finite one).")
      .def(py::init([](const py::object& p, const py::object& v, const py::object& w) {
             return BallState(vec3_argument(p, "BallState position", "m"), vec3_argument(v, "BallState velocity", "m/s"),
                              w.is_none() ? Vec3::Zero() : vec3_argument(w, "BallState spin", "rad/s"));
           }),
           py::arg("position"), py::arg("velocity"), py::arg("spin") = py::none(),
           "The same from any sequences; a wrong shape raises ValueError, a value that is not numbers "
           "TypeError (a short message naming the argument).")
      .def_readwrite("p", &BallState::p, "world_p_ball, m")
      .def_readwrite("v", &BallState::v, "world_v_ball, m/s")
      .def_readwrite("w", &BallState::w, "world_w_ball, rad/s")
      .def("vector", &BallState::vector, "The 9-vector [p; v; w].")
      .def("is_finite", &BallState::is_finite, "True when p, v and w are all finite.")
      .def("__repr__", [](const BallState& x) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "BallState(p=[%.9g, %.9g, %.9g], v=[%.9g, %.9g, %.9g], w=[%.9g, %.9g, %.9g])",
                      x.p.x(), x.p.y(), x.p.z(), x.v.x(), x.v.y(), x.v.z(), x.w.x(), x.w.y(), x.w.z());
        return std::string(buf);
      });

  py::class_<FlightModel<>>(m, "FlightModel",
                            "Constant-coefficient flight model (docs/model.md section 1): "
                            "v' = -k_d |v| v + k_l (w x v) - g e_z, world frame.")
      .def(py::init([](double kd, double kl, double gravity) {
             return FlightModel<>(ball::ConstantCoefficients(kd, kl), gravity);
           }),
           py::arg("kd"), py::arg("kl"), py::arg("gravity") = kGravity,
           "From the drag k_d (1/m), the Magnus coefficient k_l (m) and gravity (m/s^2).")
      .def_property_readonly("kd", [](const FlightModel<>& f) { return f.coefficients.drag; }, "1/m")
      .def_property_readonly("kl", [](const FlightModel<>& f) { return f.coefficients.lift; }, "m")
      .def_readonly("gravity", &FlightModel<>::gravity, "m/s^2, along -z")
      .def("acceleration", [](const FlightModel<>& f, const Vec3& v, const Vec3& w) {
             return Vec3(f.acceleration<double>(v, w));
           }, py::arg("velocity"), py::arg("spin"), "v' (m/s^2, world frame) for velocity v (m/s) and spin w (rad/s).")
      .def("valid", &FlightModel<>::valid, "True when the coefficients and gravity are finite (a usable model).");
  m.def("make_flight_model", [](const BallParams& b, double g) { return ball::make_flight_model(b, g); }, py::arg_v("ball", BallParams(), "BallParams()"), py::arg("gravity") = kGravity,
        "The flight model of a ball (validated: ValueError on bad parameters). gravity in m/s^2.");
  m.def("drag_free_model", &ball::drag_free_model, py::arg("gravity") = kGravity, "The vacuum model: a parabola.");

  py::class_<Dopri5Options>(m, "Dopri5Options", "Options of the adaptive Dormand-Prince 5(4) integration.")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_readwrite("rtol", &Dopri5Options::rtol, "relative tolerance, in [0, 1)")
      .def_readwrite("atol", &Dopri5Options::atol, "absolute tolerance (m, m/s), >= 0")
      .def_readwrite("norm", &Dopri5Options::norm, "ErrorNorm of the step-size control (RMS or max)")
      .def_readwrite("initial_step", &Dopri5Options::initial_step, "s, >= 0; 0 = automatic")
      .def_readwrite("max_step", &Dopri5Options::max_step, "s, >= 0; 0 = |duration|")
      .def_readwrite("min_step", &Dopri5Options::min_step, "s, >= 0")
      .def_readwrite("max_steps", &Dopri5Options::max_steps, "attempted steps, >= 1")
      .def_readwrite("safety", &Dopri5Options::safety, "step-size safety factor, in (0, 1]")
      .def_readwrite("min_factor", &Dopri5Options::min_factor, "smallest step-size ratio, in (0, 1]")
      .def_readwrite("max_factor", &Dopri5Options::max_factor, "largest step-size ratio, >= 1")
      .def_readwrite("beta", &Dopri5Options::beta, "PI stabilisation, in [0, 0.2]; 0 = I controller, 0.04 = Hairer PI")
      .def_readwrite("event_tolerance", &Dopri5Options::event_tolerance, "s, > 0")
      .def_readwrite("event_max_iterations", &Dopri5Options::event_max_iterations, "Brent iterations per event, >= 1")
      .def_readwrite("allow_backward", &Dopri5Options::allow_backward, "false: negative durations are invalid_duration")
      .def_readwrite("sensitivities", &Dopri5Options::sensitivities,
                     "also integrate d state(t) / d state(t0) (FlightResult.sensitivity)")
      .def("validate", &Dopri5Options::validate, "Raises ValueError naming the bad field.");

  py::class_<FlightResult>(m, "FlightResult", "Outcome of one adaptive integration.")
      .def_readonly("status", &FlightResult::status, "FlightStatus of the integration")
      .def_readonly("state", &FlightResult::state, "at time t (the end, the event, or the last accepted point)")
      .def_readonly("t", &FlightResult::t, "time reached (absolute, s)")
      .def_readonly("event_index", &FlightResult::event_index, "which event component fired (-1: none)")
      .def_property_readonly("event_hit", &FlightResult::event_hit,
                             "the flight stopped early at an event (status ok; state and t are the event's)")
      .def_readonly("event_value", &FlightResult::event_value, "g at the returned state (m)")
      .def_readonly("steps", &FlightResult::steps, "accepted steps (the iterations)")
      .def_readonly("rejected", &FlightResult::rejected, "rejected steps")
      .def_readonly("evaluations", &FlightResult::evaluations, "right-hand-side evaluations")
      .def_readonly("error", &FlightResult::error, "scaled error estimate of the last accepted step (<= 1)")
      .def_readonly("seconds", &FlightResult::seconds, "wall time of the call, s")
      .def_readonly("has_sensitivity", &FlightResult::has_sensitivity, "sensitivity holds d state(t) / d state(t0) (options.sensitivities)")
      .def_readonly("sensitivity", &FlightResult::sensitivity,
                    "9x9 d state(t) / d state(t0), rows and columns [p; v; w]");

  m.def(
      "integrate",
      [](const FlightModel<>& model, const BallState& x0, double duration, double t0, const Dopri5Options& options,
         const std::optional<std::tuple<Vec3, Vec3, double>>& plane) {
        if (!plane) {
          py::gil_scoped_release nogil;
          return ball::integrate_dopri5(model, x0, t0, duration, options);
        }
        const auto& t = *plane;
        // A plane that cannot be one is refused (a NaN or zero normal used to report ok).
        const Vec3& point = std::get<0>(t);
        const Vec3& normal = std::get<1>(t);
        const double radius = std::get<2>(t);
        if (!point.allFinite()) throw std::invalid_argument("integrate plane point: expected 3 finite numbers (m)");
        if (!normal.allFinite() || std::abs(normal.norm() - 1.0) > 1e-6)
          throw std::invalid_argument("integrate plane normal: expected a finite unit vector (|n| = 1 within 1e-6)");
        if (!(std::isfinite(radius) && radius >= 0.0))
          throw std::invalid_argument("integrate plane ball radius = " + std::to_string(radius) +
                                      ": expected a finite radius >= 0 (m)");
        const auto ev = ball::plane_contact_event(point, normal, radius);
        py::gil_scoped_release nogil;
        return ball::integrate_dopri5(model, x0, t0, duration, options, ev);
      },
      py::arg("model"), py::arg("state"), py::arg("duration"), py::arg("t0") = 0.0,
      py::arg_v("options", Dopri5Options(), "Dopri5Options()"), py::arg("plane") = py::none(),
      "Adaptive Dormand-Prince 5(4) flight of `state` from time t0 (s) over `duration` (s, negative = "
      "backward). plane = (point (m), unit normal, ball radius (m)), world frame: stop when the ball "
      "touches the plane from the normal's side (status ok, event_hit). Bad input gives a FlightStatus; a "
      "plane that is not one (a non-finite point, a normal that is not a finite unit vector, a negative or "
      "non-finite radius) raises ValueError. Releases the GIL.");
  m.def(
      "integrate_sampled",
      [](const FlightModel<>& model, const BallState& x0, double duration, double sample_dt, double t0,
         const Dopri5Options& options, int max_samples) {
        if (!(max_samples >= 1 && max_samples <= 10000000))
          throw std::invalid_argument("integrate_sampled max_samples = " + std::to_string(max_samples) +
                                      ": expected [1, 1e7]");
        if (!(std::isfinite(sample_dt) && sample_dt >= 0.0))
          throw std::invalid_argument("integrate_sampled sample_dt = " + std::to_string(sample_dt) +
                                      ": expected a finite value >= 0 (s; 0 = step ends)");
        std::vector<ball::BallSample> buf(static_cast<std::size_t>(max_samples));
        ball::SampleRecorder rec(buf.data(), max_samples, sample_dt);
        FlightResult r;
        {
          py::gil_scoped_release nogil;
          r = ball::integrate_dopri5<ball::ConstantCoefficients, ball::NoEvents, ball::SampleRecorder&>(
              model, x0, t0, duration, options, ball::NoEvents(), rec);
        }
        py::array_t<double> t(rec.count);
        py::array_t<double> x({rec.count, 9});
        auto tv = t.mutable_unchecked<1>();
        auto xv = x.mutable_unchecked<2>();
        for (int i = 0; i < rec.count; ++i) {
          tv(i) = buf[i].t;
          const auto v = buf[i].state.vector();
          for (int j = 0; j < 9; ++j) xv(i, j) = v[j];
        }
        return py::make_tuple(r, t, x, rec.dropped);
      },
      py::arg("model"), py::arg("state"), py::arg("duration"), py::arg("sample_dt") = 0.0, py::arg("t0") = 0.0,
      py::arg_v("options", Dopri5Options(), "Dopri5Options()"), py::arg("max_samples") = 100000,
      "As integrate, sampled every sample_dt seconds (0: every step end) through the dense output. "
      "Returns (FlightResult, times (n,) s, states (n, 9) [p; v; w], dropped samples). Releases the GIL.");

  py::class_<ReboundModel>(m, "ReboundModel",
                           "Impact reset map (docs/model.md section 2), paddle frame: z = outward normal "
                           "n = R e3, R = world_R_paddle.\n"
                           "  v+ = v_c + R Avv R^T (v- - v_c) + R Avw R^T w-\n"
                           "  w+ =       R Awv R^T (v- - v_c) + R Aww R^T w-")
      .def_static("from_matrices", &ReboundModel::from_matrices, py::arg("Avv"), py::arg("Avw"), py::arg("Awv"),
                  py::arg("Aww"), "A model from any constant 3x3 matrices (ValueError on a non-finite entry).")
      .def_readonly("Avv", &ReboundModel::Avv, "3x3 block of the reset map: v+ from v- (relative to the paddle)")
      .def_readonly("Avw", &ReboundModel::Avw, "m")
      .def_readonly("Awv", &ReboundModel::Awv, "1/m")
      .def_readonly("Aww", &ReboundModel::Aww, "3x3 block of the reset map: w+ from w-")
      .def_readonly("Bvv", &ReboundModel::Bvv, "(I - Avv)^-1, or its pseudo-inverse")
      .def_readonly("invertible", &ReboundModel::invertible, "the paddle velocity can be solved for (eq. 4a): Bvv invertible")
      .def(
          "apply",
          [](const ReboundModel& r, const Mat3& R, const Vec3& vc, const Vec3& vm, const Vec3& wm) {
            const ball::PostImpact o = r.apply(R, vc, vm, wm);
            return py::make_tuple(Vec3(o.v), Vec3(o.w));
          },
          py::arg("world_R_paddle"), py::arg("world_v_contact"), py::arg("v_minus"), py::arg("w_minus"),
          "The reset map: returns (v+ (m/s), w+ (rad/s)), world frame. world_v_contact: velocity of the paddle "
          "surface at the contact point (m/s).")
      .def(
          "paddle_velocity",
          [](const ReboundModel& r, const Mat3& R, const Vec3& vm, const Vec3& vp, const Vec3& wm) {
            return Vec3(r.paddle_velocity(R, vm, vp, wm));
          },
          py::arg("world_R_paddle"), py::arg("v_minus"), py::arg("v_plus"), py::arg("w_minus"),
          "The inverse (corrected eq. 4a): the contact velocity v_c (m/s, world) that maps (v-, w-) to v+.")
      .def(
          "paddle_velocity_checked",
          [](const ReboundModel& r, const Mat3& R, const Vec3& vm, const Vec3& vp, const Vec3& wm) {
            Vec3 vc = Vec3::Zero();
            double residual = 0.0;
            const ReboundStatus s = r.paddle_velocity_checked(R, vm, vp, wm, vc, residual);
            return py::make_tuple(s, vc, residual);
          },
          py::arg("world_R_paddle"), py::arg("v_minus"), py::arg("v_plus"), py::arg("w_minus"),
          "As paddle_velocity, with a status: returns (ReboundStatus, v_c, |apply(v_c).v - v+| (m/s)).");
  m.def("elastic_racket", &ball::elastic_racket, py::arg("k_p") = 1.9e-3, py::arg("e") = 0.8,
        py::arg_v("ball", BallParams(), "BallParams()"),
        "Nakashima et al. (2010) racket: tangential impulse gain k_p (kg), normal restitution e. ValueError on "
        "bad numbers.");
  m.def("mirror_rebound", &ball::mirror_rebound, py::arg("e") = 1.0,
        "Mirror reflection: Avv = diag(1, 1, -e), spin kept.");
  m.def("paddle_rotation", [](double theta, double phi) { return Mat3(batting::paddle_rotation(theta, phi)); },
        py::arg("theta"), py::arg("phi"), "world_R_paddle = R_Y(theta) R_X(phi) (rad).");
}

void bind_batting(py::module_& m) {
  status_enum(m, "ImpactStatus", "Outcome of the per-impact computation (juggler::batting::ImpactStatus).",
              batting::kImpactStatusNames);
  py::enum_<batting::PredictionMethod>(m, "PredictionMethod")
      .value("least_squares", batting::PredictionMethod::kLeastSquares)
      .value("forward", batting::PredictionMethod::kForward);
  py::enum_<batting::InitialGuess>(m, "InitialGuess")
      .value("drag_free", batting::InitialGuess::kDragFree)
      .value("linear_drag", batting::InitialGuess::kLinearDrag);
  py::enum_<batting::OrientationRule>(m, "OrientationRule")
      .value("spin_target", batting::OrientationRule::kSpinTarget)
      .value("normal_velocity", batting::OrientationRule::kNormalVelocity)
      .value("minimum_speed", batting::OrientationRule::kMinimumSpeed);
  py::enum_<batting::PaddlePlacement>(m, "PaddlePlacement")
      .value("surface_contact", batting::PaddlePlacement::kSurfaceContact)
      .value("ball_centre", batting::PaddlePlacement::kBallCentre);

  py::class_<ImpactOptions>(m, "ImpactOptions", "Options of the per-impact computation (batting/impact_plan.h).")
      .def(py::init<>(), "The defaults (the C++ struct's own).")
      .def_readwrite("prediction", &ImpactOptions::prediction, "PredictionMethod of stage 1: the paper's backward LM, or forward integration")
      .def_readwrite("initial_guess", &ImpactOptions::initial_guess, "InitialGuess of stage 2: linear drag or drag-free")
      .def_readwrite("orientation", &ImpactOptions::orientation, "OrientationRule of the paddle at the impact")
      .def_readwrite("placement", &ImpactOptions::placement, "PaddlePlacement: surface centre at p_imp - r n, or at p_imp (the paper's)")
      .def_readwrite("spin_target_x", &ImpactOptions::spin_target_x, "rad/s, paddle frame")
      .def_readwrite("spin_target_y", &ImpactOptions::spin_target_y, "rad/s, paddle frame")
      .def_readwrite("flight_tolerance", &ImpactOptions::flight_tolerance, "m")
      .def_readwrite("flight_max_step", &ImpactOptions::flight_max_step, "s")
      .def_readwrite("max_flight_steps", &ImpactOptions::max_flight_steps, "The bound on the work of one solve, counted in Dormand-Prince steps (no wall clock): a flight whose mesh has more than max_flight_steps steps is never started, and one solve does at most max_solve_work units of work, a plain step counting 1, a step with velocity sensitivities 3 (it costs ~2.6x), an orientation least-squares iteration 3 and counting a mesh's steps 1/6 per step (batting/impact_solver.h, detail::WorkBudget). Past either the solve stops with kWorkLimit, or with kNotConverged when the spin loop's last accurate pass is a usable plan. One unit is ~0.14 us on the reference machine. 400 steps cover the tested envelope with room (0.8 s backward at 7 m/s and 70 rad/s: 220); a 5 s flight needs ~6,000. The 1,000 random cases per rule of tests/test_batting.cpp take at most ~2,800 units (default rule), ~4,000 (kNormalVelocity), ~4,500 (kMinimumSpeed). Worst case with the defaults: docs/bad_input.md (bench_impact's `RESULT impact_worst`).")
      .def_readwrite("max_solve_work", &ImpactOptions::max_solve_work, "bound on the work of one solve, in Dormand-Prince steps")
      .def_readwrite("min_interval", &ImpactOptions::min_interval, "s")
      .def_readwrite("max_interval", &ImpactOptions::max_interval, "s")
      .def_readwrite("max_throw_speed", &ImpactOptions::max_throw_speed, "m/s")
      .def_readwrite("max_paddle_speed", &ImpactOptions::max_paddle_speed, "m/s")
      .def_readwrite("min_velocity_change", &ImpactOptions::min_velocity_change, "m/s")
      .def_readwrite("theta_min", &ImpactOptions::theta_min, "rad")
      .def_readwrite("theta_max", &ImpactOptions::theta_max, "rad")
      .def_readwrite("phi_min", &ImpactOptions::phi_min, "rad")
      .def_readwrite("phi_max", &ImpactOptions::phi_max, "rad")
      .def_readwrite("max_tilt", &ImpactOptions::max_tilt, "rad, between the paddle normal and world z")
      .def_readwrite("max_spin_iterations", &ImpactOptions::max_spin_iterations, "The post-impact spin enters stage 2's flight; stage 2 and the orientation rule are iterated until the spin changes by less than spin_tolerance (rad/s). The loop contracts linearly (by ~0.3 per pass with 50 rad/s of spin) and Broyden's steps speed it up (<= 8 passes over the 1,000 random cases of tests/test_batting.cpp with spin up to 70 rad/s); without incoming spin and with the default rule the spin is zero and one pass suffices.")
      .def_readwrite("spin_tolerance", &ImpactOptions::spin_tolerance, "rad/s")
      .def_readwrite("stage_tolerance", &ImpactOptions::stage_tolerance, "m, m/s")
      .def_readwrite("stage_failure", &ImpactOptions::stage_failure, "m, m/s")
      .def("validate", &ImpactOptions::validate, "Raises ValueError naming the bad field.");

  py::class_<ImpactPlan>(m, "ImpactPlan", "Everything the per-impact computation decides; world frame, SI units.")
      .def_readonly("status", &ImpactPlan::status, "ImpactStatus of the plan")
      .def_readonly("p_imp", &ImpactPlan::p_imp, "ball centre at the impact instant (m)")
      .def_readonly("v_minus", &ImpactPlan::v_minus, "incoming velocity (m/s)")
      .def_readonly("w_minus", &ImpactPlan::w_minus, "incoming spin (rad/s)")
      .def_readonly("v_plus", &ImpactPlan::v_plus, "post-impact velocity that reaches the target in dt_out (m/s)")
      .def_readonly("w_plus", &ImpactPlan::w_plus, "predicted post-impact spin (rad/s)")
      .def_readonly("theta", &ImpactPlan::theta, "rad, R = R_Y(theta) R_X(phi)")
      .def_readonly("phi", &ImpactPlan::phi, "rad")
      .def_readonly("world_R_paddle", &ImpactPlan::world_R_paddle, "paddle orientation at the impact")
      .def_readonly("normal", &ImpactPlan::normal, "n = R e3")
      .def_readonly("world_p_paddle", &ImpactPlan::world_p_paddle, "paddle surface centre (m)")
      .def_readonly("world_v_paddle", &ImpactPlan::world_v_paddle, "paddle linear velocity (m/s)")
      .def_readonly("world_w_paddle", &ImpactPlan::world_w_paddle, "paddle angular velocity (rad/s)")
      .def_readonly("stage1_residual", &ImpactPlan::stage1_residual, "m, m/s")
      .def_readonly("stage2_residual", &ImpactPlan::stage2_residual, "m")
      .def_readonly("orientation_residual", &ImpactPlan::orientation_residual, "residual of the orientation rule's conditions")
      .def_readonly("stage1_iterations", &ImpactPlan::stage1_iterations, "LM iterations of stage 1")
      .def_readonly("stage2_iterations", &ImpactPlan::stage2_iterations, "LM iterations of stage 2")
      .def_readonly("orientation_iterations", &ImpactPlan::orientation_iterations, "iterations of the orientation rule's solve")
      .def_readonly("spin_iterations", &ImpactPlan::spin_iterations, "stage-2 / orientation passes for the spin")
      .def_readonly("flight_work", &ImpactPlan::flight_work, "step units")
      .def_readonly("solve_time_us", &ImpactPlan::solve_time_us, "microseconds");

  py::class_<Solver>(m, "ImpactSolver",
                     "The per-impact computation (docs/model.md section 3): stage 1 predicts the impact, stage 2 "
                     "the throw, then the paddle orientation and velocity. Not thread-safe: one solver per thread.")
      .def(
          "solve",
          [](Solver& s, const BallState& measured, double dt_in, double dt_out, const Vec3& target) {
            ImpactPlan plan;
            {
              py::gil_scoped_release nogil;
              s.solve(measured, dt_in, dt_out, target, plan);
            }
            return plan;
          },
          py::arg("measured"), py::arg("dt_in"), py::arg("dt_out"), py::arg("target"),
          "Plan the impact of a ball measured now (world frame) that flies dt_in (s) to the impact, then "
          "dt_out (s) to the target (m). Never raises: bad input gives plan.status. Releases the GIL.")
      .def(
          "solve",
          // Reached for arguments the typed overload takes only with conversion (pybind11 tries
          // every overload without conversion first): the same solve, or a short error.
          [](Solver& s, const py::object& measured, const py::object& dt_in, const py::object& dt_out,
             const py::object& target) -> ImpactPlan {
            if (!py::isinstance<BallState>(measured))
              throw py::type_error("ImpactSolver.solve measured: expected a BallState, got " +
                                   std::string(py::str(py::type::handle_of(measured).attr("__name__"))));
            double t[2];
            const py::object* dt[2] = {&dt_in, &dt_out};
            for (int k = 0; k < 2; ++k) {
              try {
                t[k] = dt[k]->cast<double>();
              } catch (const py::cast_error&) {
                throw py::type_error(std::string("ImpactSolver.solve ") + (k ? "dt_out" : "dt_in") +
                                     ": expected a number (s), got " +
                                     std::string(py::str(py::type::handle_of(*dt[k]).attr("__name__"))));
              }
            }
            const BallState x = measured.cast<BallState>();
            const Vec3 p_des = vec3_argument(target, "ImpactSolver.solve target", "m");
            ImpactPlan plan;
            {
              py::gil_scoped_release nogil;
              s.solve(x, t[0], t[1], p_des, plan);
            }
            return plan;
          },
          py::arg("measured"), py::arg("dt_in"), py::arg("dt_out"), py::arg("target"),
          "The same for arguments given as sequences; a wrong shape raises ValueError, a wrong type "
          "TypeError (a short message naming the argument).")
      .def(
          "time_solves",
          [](Solver& s, const BallState& measured, double dt_in, double dt_out, const Vec3& target, int n) {
            if (n < 1 || n > 100000000)
              throw std::invalid_argument("ImpactSolver.time_solves n = " + std::to_string(n) + ": expected [1, 1e8]");
            ImpactPlan plan;
            py::gil_scoped_release nogil;
            const auto t0 = std::chrono::steady_clock::now();
            for (int i = 0; i < n; ++i) s.solve(measured, dt_in, dt_out, target, plan);
            const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (!usable(plan.status))
              throw std::runtime_error(std::string("ImpactSolver.time_solves: the plan failed: ") + to_string(plan.status));
            return total;
          },
          py::arg("measured"), py::arg("dt_in"), py::arg("dt_out"), py::arg("target"), py::arg("n"),
          "Benchmark helper (benchmarks/bench_python.py): n solves of the same inputs in a C++ loop; returns "
          "the total wall time (s). RuntimeError if the plan is not usable. Releases the GIL.");
  m.def(
      "make_default_impact_solver",
      [](const ImpactOptions& o, const BallParams& b) { return batting::make_default_impact_solver(o, b); },
      py::arg_v("options", ImpactOptions(), "ImpactOptions()"), py::arg_v("ball", BallParams(), "BallParams()"),
      "The defaults of docs/model.md sections 1-2: constant-coefficient flight and the elastic racket "
      "(k_p = 1.9e-3 kg, e = 0.8). ValueError on bad options or ball parameters.");
}

}  // namespace
}  // namespace juggler::python

PYBIND11_MODULE(_juggler, m) {
  namespace jp = juggler::python;
  m.doc() = "juggler: dual-hand ball juggling after Serra et al., IFAC 2017 (docs/python.md). World frame, z up, "
            "SI units.";
  m.attr("__version__") = juggler::version();
  m.attr("GRAVITY") = juggler::kGravity;
  jp::bind_ball(m);
  jp::bind_batting(m);
  jp::bind_sim(m);
  jp::bind_robot(m);
  jp::bind_nls(m);
  jp::bind_planning(m);
  jp::bind_sweep(m);
}
