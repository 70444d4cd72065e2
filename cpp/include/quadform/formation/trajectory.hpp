// The leader's mission trajectory (Section V: a ramp; also a circle and timed waypoints).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "quadform/comm/link.hpp"
#include "quadform/detail/finite.hpp"
#include "quadform/detail/validate.hpp"
#include "quadform/math.hpp"
#include "quadform/plant/types.hpp"

namespace quadform {

/// The fastest and the most accelerated leader trajectory accepted (a quadrotor of this kind flies neither):
/// beyond them the references (and their derivatives) only saturate the vehicle or overflow.
inline constexpr double kMaxLeaderSpeed = 50.0;         // [m/s]
inline constexpr double kMaxLeaderAcceleration = 50.0;  // [m/s^2]

/// `LeaderTrajectory::trajectory` and `::yaw` as the step branches on them (parsed once: `path()`, `heading()`).
enum class LeaderPath : std::uint8_t { kRamp, kCircle, kWaypoints };
enum class LeaderHeading : std::uint8_t { kConstant, kAlongPath };

template <typename Scalar>
struct LeaderTrajectory {
  std::string trajectory{"ramp"};                                          ///< "ramp" | "circle" | "waypoints"
  Vector3<Scalar> start{Vector3<Scalar>::Zero()};                          ///< [m] ramp: p(0)
  Vector3<Scalar> velocity{Scalar(0.3), Scalar(0.4), Scalar(0.2)};         ///< [m/s] ramp: slope
  Vector3<Scalar> center{Vector3<Scalar>::Zero()};                         ///< [m] circle: centre
  Scalar radius{Scalar(5)};                                                ///< [m] circle, (0, inf)
  Scalar angular_rate{Scalar(0.1)};                                        ///< [rad/s] circle, finite
  std::vector<std::array<Scalar, 4>> waypoints{};                          ///< waypoints: [t, x, y, z] rows
  Scalar psi_deg{Scalar(0)};                                               ///< [deg] yaw (along_path: offset)
  /// Not in the paper (its leader keeps psi_1d = 0): "constant": yaw = psi_deg; "along_path": the
  /// direction of the horizontal velocity plus psi_deg, unwrapped (circle: yaw rate = angular_rate; waypoints:
  /// each leg's heading, turned the short way at each waypoint, held while not moving horizontally).
  std::string yaw{"constant"};

  /// The kind of `trajectory` (a name validate() refuses reads as the ramp).
  LeaderPath path() const noexcept {
    return trajectory == "circle" ? LeaderPath::kCircle
           : trajectory == "waypoints" ? LeaderPath::kWaypoints
                                       : LeaderPath::kRamp;
  }
  /// The kind of `yaw` (a name validate() refuses reads as constant).
  LeaderHeading heading() const noexcept {
    return yaw == "along_path" ? LeaderHeading::kAlongPath : LeaderHeading::kConstant;
  }

  Validation validate() const {
    detail::Checker c;
    c.require(trajectory == "ramp" || trajectory == "circle" || trajectory == "waypoints", "trajectory", [&] {
      return "= '" + trajectory + "' is not one of: ramp, circle, waypoints";
    });
    c.require(yaw == "constant" || yaw == "along_path", "yaw", [&] {
      return "= '" + yaw + "' is not one of: constant, along_path";
    });
    c.require(detail::all_finite(start), "start", "must be 3 finite numbers");
    c.require(detail::all_finite(velocity), "velocity", "must be 3 finite numbers");
    c.require(detail::all_finite(center), "center", "must be 3 finite numbers");
    c.in_range("psi_deg", psi_deg, -360.0, 360.0, false, false);
    const auto flyable = [&c](const char* field, double speed, double acceleration) {
      c.require(!(speed > kMaxLeaderSpeed), field, [&] {
        return "gives a leader speed of " + detail::num(speed) + " m/s: allowed up to " +
               detail::num(kMaxLeaderSpeed) + " m/s";
      });
      c.require(!(acceleration > kMaxLeaderAcceleration), field, [&] {
        return "gives a leader acceleration of " + detail::num(acceleration) + " m/s^2: allowed up to " +
               detail::num(kMaxLeaderAcceleration) + " m/s^2";
      });
    };
    if (path() == LeaderPath::kRamp && c.ok()) flyable("velocity", double(velocity.norm()), 0.0);
    if (path() == LeaderPath::kCircle) {
      c.positive("radius", radius).finite("angular_rate", angular_rate);
      const double r = double(radius), w = std::abs(double(angular_rate));
      if (c.ok()) flyable("angular_rate", r * w, r * w * w);
    }
    if (path() == LeaderPath::kWaypoints) {
      c.require(!waypoints.empty(), "waypoints", "needs at least one [t, x, y, z] row");
      for (std::size_t i = 0; i < waypoints.size() && c.ok(); ++i) {
        bool finite = true;
        for (Scalar v : waypoints[i]) finite = finite && std::isfinite(double(v));
        c.require(finite, "waypoints", [&] {
          return "row " + std::to_string(i) + " has a non-finite number";
        });
        c.require(i == 0 || waypoints[i][0] > waypoints[i - 1][0], "waypoints", [&] {
          return "row " + std::to_string(i) + ": times must increase strictly";
        });
        if (i > 0 && c.ok()) {
          const Scalar dt = waypoints[i][0] - waypoints[i - 1][0];
          const Vector3<Scalar> d(waypoints[i][1] - waypoints[i - 1][1], waypoints[i][2] - waypoints[i - 1][2],
                                  waypoints[i][3] - waypoints[i - 1][3]);
          const std::string row = "row " + std::to_string(i);
          c.require(!(double(d.norm() / dt) > kMaxLeaderSpeed), "waypoints", [&] {
            return row + " gives a leader speed of " + detail::num(double(d.norm() / dt)) +
                   " m/s: allowed up to " + detail::num(kMaxLeaderSpeed) + " m/s";
          });
        }
      }
    }
    return c.result();
  }

  /// The reference at time t (acceleration and yaw rate where the trajectory has them, else zero).
  ReferencePacket<Scalar> sample(Scalar t) const noexcept { return sample(t, path(), heading()); }

  /// The same with the kinds parsed beforehand (`path()`, `heading()`): what a real-time loop calls, with no
  /// string compared in its step.
  ReferencePacket<Scalar> sample(Scalar t, LeaderPath kind, LeaderHeading yaw_kind) const noexcept {
    ReferencePacket<Scalar> r;
    r.stamp = t;
    const Scalar psi0 = deg_to_rad(psi_deg);
    const bool along = yaw_kind == LeaderHeading::kAlongPath;
    r.yaw = psi0;
    if (kind == LeaderPath::kCircle) {
      const Scalar wt = angular_rate * t, c = std::cos(wt), s = std::sin(wt);
      r.position = center + radius * Vector3<Scalar>(c, s, Scalar(0));
      r.velocity = radius * angular_rate * Vector3<Scalar>(-s, c, Scalar(0));
      r.acceleration = -radius * angular_rate * angular_rate * Vector3<Scalar>(c, s, Scalar(0));
      if (along) {  // the tangent, continuous in t: wt + pi/2 turning left, wt - pi/2 turning right
        const Scalar half_pi = Scalar(1.5707963267948966);
        r.yaw = psi0 + wt + (angular_rate < Scalar(0) ? -half_pi : half_pi);
        r.yaw_rate = angular_rate;
      }
    } else if (kind == LeaderPath::kWaypoints) {
      const auto at = [&](std::size_t i) {
        return Vector3<Scalar>(waypoints[i][1], waypoints[i][2], waypoints[i][3]);
      };
      std::size_t i = 0;
      while (i + 1 < waypoints.size() && waypoints[i + 1][0] <= t) ++i;
      if (i + 1 >= waypoints.size() || t < waypoints[0][0]) {
        r.position = at(t < waypoints[0][0] ? 0 : i);  // before the first and after the last: held
      } else {
        const Scalar dt = waypoints[i + 1][0] - waypoints[i][0];
        r.velocity = (at(i + 1) - at(i)) / dt;
        r.position = at(i) + r.velocity * (t - waypoints[i][0]);
      }
      if (along) r.yaw = psi0 + leg_heading(t < waypoints[0][0] ? 0 : i);
    } else {  // ramp
      r.position = start + velocity * t;
      r.velocity = velocity;
      if (along && (velocity(0) != Scalar(0) || velocity(1) != Scalar(0))) {
        r.yaw = psi0 + std::atan2(velocity(1), velocity(0));
      }
    }
    return r;
  }

 private:
  /// waypoints, yaw along_path: the heading flown on leg `last` (from row last to last + 1; after the last
  /// row, the last leg's), each leg's heading the previous one's plus the short turn to it; legs without
  /// horizontal motion keep the heading before them, and the legs before the first moving one take its heading.
  Scalar leg_heading(std::size_t last) const noexcept {
    Scalar heading{0};
    bool found = false;
    const std::size_t legs = waypoints.size() > 1 ? waypoints.size() - 1 : 0;
    for (std::size_t j = 0; j < legs && (j <= last || !found); ++j) {
      const Scalar dx = waypoints[j + 1][1] - waypoints[j][1], dy = waypoints[j + 1][2] - waypoints[j][2];
      if (dx == Scalar(0) && dy == Scalar(0)) continue;
      const Scalar direction = std::atan2(dy, dx);
      heading = found ? heading + wrap_angle(direction - heading) : direction;
      found = true;
    }
    return heading;
  }
};

}  // namespace quadform
