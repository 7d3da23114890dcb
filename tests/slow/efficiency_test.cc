// Statistical efficiency and honest sigmas (issue 17, "The solve issue's open
// targets, settled"): over seeds 1-8 of handheld, nodal_pan and focus_pull
// (the ideal take at each scenario's test size; generated here, truth read
// only by this test), the errors of the quantities the solve reports a sigma
// for are as large as those sigmas say: the RMS of the errors within 1.3x of
// the RMS of the reported sigmas, either way.
//
// Quantities: the tilt (the gravity direction's error, a 2-D angle, against
// the reported sqrt(trace) sigma: E|e|^2 = trace, 2 degrees of freedom), the
// relative scale (eval's similarity scale against report's relative sigma;
// not on nodal_pan, whose positions span < 5 cm) and td. Positions have no
// reported sigma (the solve reports the scale's and the tilt's, which is
// what a position error after yaw + translation is made of), so the issue's
// "position" is read as the scale here.
//
// The statistic: T = sum_i e_i^2 / sigma_i^2 over every quantity, scenario
// and seed, ~ chi-square(k) when the sigmas are right; k = 8 x (2 tilt + 1
// td) x 3 + 8 x 1 scale x 2 = 88. The 1.3x on the RMS ratio is the
// band 1/1.3^2 <= T / k <= 1.3^2, i.e. [52.1, 148.7]; the two-sided 99.9 %
// interval of chi-square(88) is [51.4, 133.5] (Wilson-Hilferty), so the band
// holds a correct solve with a false alarm below 0.1 %. Each quantity alone
// is also held to its own chi-square's 99.9 % interval (its k is smaller, so
// that interval is wider than 1.3x: tilt k = 48, td 24, scale 16).
//
// Not in the default suite (-DPUPILTRACK_SLOW_TESTS=ON registers it as
// slow/efficiency): 24 solves with covariance, 18 min at load ~4 (focus_pull's
// 96 frames are most of it). Measured 2026-12-21 (main at a2453e8): pooled T / k
// = 1.33 (in the band); tilt T = 21.6 of 48 dof, below its interval (22.0:
// the tilt sigmas are pessimistic, RMS error / RMS sigma 1.07); scale 23.2 of
// 16 (1.47); td 72.4 of 24, above its interval (53.6): focus_pull seeds 5-7
// miss td by -2.1 / -3.2 / -2.3 ms against sigmas of 0.62-0.66 ms (3.2-5.2
// sigma), handheld and nodal_pan within 2.2 sigma. So this test fails today
// on focus_pull's td. At 8c35e4c (the init's speed-up) 5.7 min idle, the same
// verdict: pooled 1.28, td 71.1 of 24 (the same three seeds).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "tests/solver/consistency_util.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

struct Normalised {
  double sum = 0;  // sum of e^2 / sigma^2
  int dof = 0;
  double err2 = 0, sigma2 = 0;  // for the RMS ratio printed
  void Add(double e, double sigma, int k) {
    sum += e * e / (sigma * sigma);
    dof += k;
    err2 += e * e;
    sigma2 += sigma * sigma;
  }
};

TEST(Efficiency, ErrorsAsLargeAsTheReportedSigmasOverSeeds) {
  std::map<std::string, Normalised> per;  // tilt, scale, td
  Normalised all;
  for (const char* scenario : {"handheld", "nodal_pan", "focus_pull"}) {
    for (int seed = 1; seed <= 8; ++seed) {
      SCOPED_TRACE(std::string(scenario) + " seed " + std::to_string(seed));
      synth::SynthOptions so;
      so.scenario = scenario;
      so.seed = uint64_t(seed);
      SolveOptions opt;
      opt.num_threads = 2;
      const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_efficiency_" +
                              scenario + std::to_string(seed);
      const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/solve");
      const SolveResult& r = s.result;
      ASSERT_TRUE(r.uncertainty.covariance_ok);
      const double tilt_e = s.ev.gravity_rmse_deg * M_PI / 180.0;
      const double td_e = r.state.td_s - s.params["time_offset_td_s"].get<double>();
      ASSERT_GT(r.uncertainty.tilt_sigma_rad, 0);
      ASSERT_GT(r.uncertainty.td_sigma_s, 0);
      per["tilt"].Add(tilt_e, r.uncertainty.tilt_sigma_rad, 2);
      all.Add(tilt_e, r.uncertainty.tilt_sigma_rad, 2);
      per["td"].Add(td_e, r.uncertainty.td_sigma_s, 1);
      all.Add(td_e, r.uncertainty.td_sigma_s, 1);
      std::cerr << scenario << " seed " << seed << ": tilt " << tilt_e * 180 / M_PI << " deg / "
                << r.uncertainty.tilt_sigma_rad * 180 / M_PI << ", td " << td_e * 1e3 << " ms / "
                << r.uncertainty.td_sigma_s * 1e3;
      if (std::string(scenario) != "nodal_pan") {
        ASSERT_TRUE(s.ev.scale_error.has_value());
        ASSERT_GT(r.uncertainty.scale_sigma_rel, 0);
        per["scale"].Add(*s.ev.scale_error, r.uncertainty.scale_sigma_rel, 1);
        all.Add(*s.ev.scale_error, r.uncertainty.scale_sigma_rel, 1);
        std::cerr << ", scale " << *s.ev.scale_error * 100 << " % / " << r.uncertainty.scale_sigma_rel * 100;
      }
      std::cerr << "\n";
    }
  }
  for (const auto& [name, n] : per) {
    const auto [lo, hi] = Chi2Interval(n.dof);
    std::cerr << name << ": sum " << n.sum << " over " << n.dof << " dof (99.9 % interval " << lo
              << " - " << hi << "), RMS error / RMS sigma " << std::sqrt(n.err2 / n.sigma2)
              << "\n";
    EXPECT_GE(n.sum, lo) << name << ": the errors are smaller than the sigmas say";
    EXPECT_LE(n.sum, hi) << name << ": the errors are larger than the sigmas say";
  }
  ASSERT_EQ(all.dof, 88);
  const auto [lo, hi] = Chi2Interval(all.dof);
  std::cerr << "all: sum / dof " << all.sum / all.dof << " (band " << 1 / (1.3 * 1.3) << " - "
            << 1.3 * 1.3 << "; 99.9 % interval " << lo / all.dof << " - " << hi / all.dof
            << ")\n";
  EXPECT_GE(all.sum / all.dof, 1 / (1.3 * 1.3));
  EXPECT_LE(all.sum / all.dof, 1.3 * 1.3);
}

}  // namespace
}  // namespace pt
