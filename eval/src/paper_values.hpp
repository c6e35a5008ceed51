// The paper's numbers that the report prints: its start pose and what it reports, quoted next to
// this project's measurements (docs/report.md). Every number of the report taken from the paper is
// here, with the part that prints it.
#pragma once

#include <array>

namespace siftservo::eval::paper {

// Part 1, Fig. 3: the error of the rotation estimate Delta f_gamma over a full turn [deg].
inline constexpr double kGammaMeanAbsErrorDeg = 0.52;
inline constexpr double kGammaStdDeg = 0.4;
inline constexpr double kGammaMaxAbsErrorDeg = 1.3;

// Part 2, Table I: the same error against the tilt of the view [deg], printed with two decimals.
inline constexpr std::array<double, 7> kTable1TiltsDeg{0, 5, 10, 15, 20, 25, 30};
inline constexpr std::array<double, 7> kTable1MeanAbsErrorDeg{0.52, 0.26, 0.36, 1.05, 0.88, 0.92, 1.13};
inline constexpr std::array<double, 7> kTable1SigmaDeg{1.13, 1.50, 1.10, 2.60, 3.11, 3.44, 4.59};

// Part 4, Figs. 7 to 10: the paper's start (displacement from the reference; dz > 0 is farther) and
// reference distance, and the final task errors of its KATANA runs.
struct StartPose {
  double dx_mm, dy_mm, dz_mm, dalpha_deg, dgamma_deg;
};
inline constexpr StartPose kStart{-50, -60, 50, 23, -60};
inline constexpr double kReferenceDistanceMm = 130;
/// A final task error the paper reports [mm, deg]; it reports no beta.
struct FinalError {
  int iterations;  ///< of the run; 0: not reported
  double x_mm, y_mm, z_mm, alpha_deg, gamma_deg;
};
inline constexpr FinalError kJacobianFinalError{150, 0.75, 1.2, 0.5, 0.65, 1.5};  // exact Jacobian
inline constexpr FinalError kDecoupledFinalError{0, 0.15, 1.0, 1.0, 0.2, 1.5};    // decoupled

// Part 5: the exact-Jacobian controller fails for tilts of the reference plane beyond this [deg].
inline constexpr double kJacobianMaxTiltDeg = 30;

}  // namespace siftservo::eval::paper
