// Runs the paper's Simulation 1 with and without ESO from plain C++ and prints the gust error it leaves:
// an example of the library used without Python (as flight-software code would).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <quadform/quadform.hpp>

namespace {
double peak_to_peak(const quadform::TrackingRecord<double>& r, int col, double t0) {
  double lo = INFINITY, hi = -INFINITY;
  for (long k = 0; k < r.rows; ++k) {
    if (r.t(k) >= t0) {
      lo = std::min(lo, r.state(k, col));
      hi = std::max(hi, r.state(k, col));
    }
  }
  return hi - lo;
}
}  // namespace

int main() {
  quadform::TrackingScenario<double> sc;  // the defaults are the paper's Simulation 1
  if (auto err = sc.validate()) {
    std::fprintf(stderr, "invalid scenario: %s\n", err->what().c_str());
    return 2;
  }
  for (bool eso : {true, false}) {
    sc.control.eso = eso;
    const auto rec = quadform::simulate_tracking(sc);
    std::printf("%-12s diverged=%d  p2p(t>=15 s): x %.4f m  y %.4f m  z %.4f m\n", eso ? "with ESO" : "without ESO",
                rec.diverged, peak_to_peak(rec, quadform::kX, 15.0), peak_to_peak(rec, quadform::kY, 15.0),
                peak_to_peak(rec, quadform::kZ, 15.0));
  }
  return 0;
}
