#pragma once
/** @file
Time-varying LQR around the on-board attitude controller (Landry et al. section V, eq. (19)-(24)).

The nominal x0(t), u0(t) come from differential flatness (flatness/flatness.h) and
NominalAttitudeCommand(); A(t), B(t) from LinearizeCascade(). The Riccati equation

  -S' = Q - S B R^{-1} B^T S + S A + A^T S                                  (24)

is integrated backward with classical RK4 on a uniform grid from S(t_f) = the infinite-horizon
LQR solution at the final hover (or a given terminal cost), and K(t) = R^{-1} B(t)^T S(t) is stored
on the grid and interpolated linearly. A grid step on which RK4 goes unstable (S changing by more than
half its norm) is split into four substeps, recursively up to 64. The command sent to the vehicle is
u = u0(t) - K(t) (x - x0(t)), angles of x - x0 wrapped to (-pi, pi]. Before t = 0 the controller
holds the start; after t_f it is the infinite-horizon LQR at the final hover. */

#include <vector>

#include <Eigen/Core>

#include "clutterfly/control/attitude_controller.h"
#include "clutterfly/control/cascade.h"
#include "clutterfly/control/lqr.h"
#include "clutterfly/flatness/flat_outputs.h"
#include "clutterfly/flatness/flatness.h"
#include "clutterfly/model/vehicle.h"
#include "clutterfly/trajectory/piecewise_polynomial.h"

namespace clutterfly::control {

/** Default diagonal of Q: position 5000 1/m^2, roll-pitch-yaw 10 1/rad^2, velocity 100
1/(m/s)^2, body rates 0.1 1/(rad/s)^2 (one unit of cost at about 1.4 cm, 0.3 rad, 0.1 m/s,
3 rad/s). */
StateVector DefaultTvlqrStateWeights();
/** Default diagonal of R: desired angles 300 1/rad^2, desired rates 1 1/(rad/s)^2, w0^2 0.2
1/u^4. The angle weight is high on purpose: the 12-state model has no motor lag, and cheaper
angle commands give gains that drive the real (lagging) attitude loop into a limit cycle
(docs/simulation.md shows the sweep). */
InputVector DefaultTvlqrInputWeights();

/** Options of TvlqrController::Synthesize(). */
struct TvlqrOptions {
  /** Diagonal of Q (each >= 0). */
  StateVector q_diagonal{DefaultTvlqrStateWeights()};
  /** Diagonal of R (each > 0). */
  InputVector r_diagonal{DefaultTvlqrInputWeights()};
  /** Riccati grid step, seconds; > 0 (the grid is made uniform with at most this step). */
  double step{0.002};
  /** Battery voltage assumed by the linearization, volts; 0 means the nominal voltage. */
  double model_voltage{0.0};
  /** Terminal cost S(t_f), 12 x 12 symmetric PSD; empty means the infinite-horizon LQR S at the
  final hover. */
  Eigen::MatrixXd terminal_cost;
  flatness::FlatnessOptions flatness;
  CareOptions care;
};

/** The nominal at one time. */
struct TvlqrNominal {
  flatness::FlatState flat;
  StateVector x;
  AttitudeCommand u;
};

/** x - x0 with the three angle components wrapped to (-pi, pi]. */
StateVector StateError(const StateVector& x, const StateVector& x0);

/** A synthesized TVLQR: gains on a grid plus the nominal (evaluated exactly on demand). */
class TvlqrController {
 public:
  /** @throws std::invalid_argument if an option is out of range, the trajectory has fewer than 3
  outputs, or terminal_cost has the wrong size.
  @throws std::domain_error (flatness) if the trajectory meets a thrust or Euler singularity.
  @throws std::runtime_error if the CARE at the final hover does not converge (an unstabilizable
  weight choice), or if the Riccati integration diverges even after splitting a grid step into
  64 (a trajectory far too aggressive for the model). */
  static TvlqrController Synthesize(const trajectory::PiecewisePolynomial& trajectory,
                                    const model::VehicleParameters& params,
                                    const TvlqrOptions& options = {});

  /** Nominal at time t (seconds; clamped to the trajectory, hover outside). */
  TvlqrNominal NominalAt(double t) const;
  /** K(t), 7 x 12 (interpolated; the final LQR gain after t_f). */
  Eigen::Matrix<double, 7, 12> GainAt(double t) const;
  /** S(t), 12 x 12 (interpolated). */
  Eigen::Matrix<double, 12, 12> CostToGoAt(double t) const;
  /** u = u0(t) - K(t) (x - x0(t)) for the state estimate x = [p, rpy, v, w_B]. */
  AttitudeCommand Command(double t, const StateVector& x_estimate) const;

  /** Trajectory duration t_f, seconds. */
  double duration() const { return duration_; }
  /** Grid times (seconds, uniform, from 0 to t_f) and the gains and cost-to-go on them. */
  const std::vector<double>& times() const { return times_; }
  const std::vector<Eigen::Matrix<double, 7, 12>>& gains() const { return gains_; }
  const std::vector<Eigen::Matrix<double, 12, 12>>& cost_to_go() const { return costs_; }
  /** Infinite-horizon LQR at the final hover. */
  const LqrResult& final_lqr() const { return final_lqr_; }
  const model::VehicleParameters& vehicle() const { return params_; }
  /** The trajectory's flat outputs (held at the ends outside [0, t_f]). */
  const flatness::FlatOutputSampler& sampler() const { return sampler_; }
  /** Voltage the linearization assumed, volts. */
  double model_voltage() const { return voltage_; }
  /** How many Riccati steps had to be split into substeps (0 when the grid is fine enough). */
  int riccati_splits() const { return riccati_splits_; }

 private:
  TvlqrController(const trajectory::PiecewisePolynomial& trajectory,
                  const model::VehicleParameters& params, const TvlqrOptions& options);

  flatness::FlatOutputSampler sampler_;
  model::VehicleParameters params_;
  flatness::FlatnessOptions flatness_options_;
  double voltage_{0.0};
  double duration_{0.0};
  std::vector<double> times_;
  std::vector<Eigen::Matrix<double, 7, 12>> gains_;
  std::vector<Eigen::Matrix<double, 12, 12>> costs_;
  LqrResult final_lqr_;
  int riccati_splits_{0};
};

}  // namespace clutterfly::control
