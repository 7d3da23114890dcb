#include "datasets_synth/imu_sim.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pt::synth {

DriftingClock::DriftingClock(double nominal_hz, std::vector<Term> terms, double phase0)
    : nominal_hz_(nominal_hz), terms_(std::move(terms)), phase0_(phase0) {
  double sum = 0;
  for (const Term& t : terms_) sum += std::abs(t.amplitude);
  if (!(nominal_hz > 0) || !(sum < 0.5)) {
    throw std::invalid_argument("DriftingClock: rate must be > 0 and vary by less than 50%");
  }
}

DriftingClock DriftingClock::Random(double nominal_hz, double variation, int n_terms,
                                    double min_freq_hz, double max_freq_hz, Rng& rng) {
  std::vector<Term> terms;
  std::vector<double> w;
  double wsum = 0;
  for (int i = 0; i < n_terms; ++i) {
    w.push_back(Uniform(rng, 0.2, 1.0));
    wsum += w.back();
  }
  for (int i = 0; i < n_terms; ++i) {
    Term t;
    t.amplitude = variation * w[size_t(i)] / wsum * (Uniform01(rng) < 0.5 ? -1.0 : 1.0);
    t.freq_hz = Uniform(rng, min_freq_hz, max_freq_hz);
    t.phase_rad = Uniform(rng, 0.0, 2.0 * M_PI);
    terms.push_back(t);
  }
  const double phase0 = Uniform01(rng);
  return DriftingClock(nominal_hz, std::move(terms), phase0);
}

double DriftingClock::Rate(double t) const {
  double r = 1.0;
  for (const Term& k : terms_)
    r += k.amplitude * std::sin(2.0 * M_PI * k.freq_hz * t + k.phase_rad);
  return nominal_hz_ * r;
}

double DriftingClock::Phase(double t) const {
  double p = t;
  for (const Term& k : terms_) {
    const double w = 2.0 * M_PI * k.freq_hz;
    p += k.amplitude * (std::cos(k.phase_rad) - std::cos(w * t + k.phase_rad)) / w;
  }
  return phase0_ + nominal_hz_ * p;
}

double DriftingClock::TimeOfPhase(double phase) const {
  // P is strictly increasing with P' = r(t) in [0.5 r0, 1.5 r0]: Newton from
  // the constant-rate guess converges in a few steps.
  double t = (phase - phase0_) / nominal_hz_;
  for (int it = 0; it < 60; ++it) {
    const double step = (Phase(t) - phase) / Rate(t);
    t -= step;
    if (std::abs(step) < 1e-13 * (1.0 + std::abs(t))) break;
  }
  return t;
}

bool ImuSimOptions::Check() const {
  auto pos = [](double x) { return x > 0 && std::isfinite(x); };
  auto nonneg = [](double x) { return x >= 0 && std::isfinite(x); };
  return pos(rate_nominal_hz) && nonneg(rate_variation) && rate_variation < 0.3 &&
         rate_terms >= 0 && rate_terms <= 8 && pos(rate_min_freq_hz) &&
         rate_max_freq_hz >= rate_min_freq_hz && std::isfinite(rate_max_freq_hz) &&
         nonneg(accel_noise_density) && nonneg(gyro_noise_density) && nonneg(accel_bias_rw) &&
         nonneg(gyro_bias_rw) && nonneg(accel_bias0_sigma) && nonneg(gyro_bias0_sigma) &&
         nonneg(mag_noise_sigma) && nonneg(mag_field_T) && std::isfinite(mag_inclination_deg) &&
         nonneg(accel_bias_wander) && nonneg(gyro_bias_wander) && pos(wander_min_period_s) &&
         wander_max_period_s >= wander_min_period_s && std::isfinite(wander_max_period_s);
}

double ImuSimOptions::AccelSigma() const {
  return accel_noise_density * std::sqrt(rate_nominal_hz);
}
double ImuSimOptions::GyroSigma() const { return gyro_noise_density * std::sqrt(rate_nominal_hz); }

uint16_t TimeToTicks(double t, uint16_t tick0) {
  const long long ticks = std::llround(t * kTickHz) + tick0;
  return uint16_t(((ticks % 65536) + 65536) % 65536);
}

namespace {

// Index of the poll delivering a burst completed at t_last: the k with
// t_{k-1} < t_last <= t_k, t_k = k T (t_{-1} = -T).
int DeliveringPoll(double t_last, double T) {
  int k = int(std::ceil(t_last / T));
  while (k * T < t_last) ++k;
  while ((k - 1) * T >= t_last) --k;
  return k;
}

}  // namespace

ImuSimulation SimulateImu(const BodyTrajectory& trajectory, const PollSchedule& schedule,
                          const ImuSimOptions& o, const SynthK61& k61, Rng& rng,
                          const std::function<void(double)>& progress,
                          const ImuMeasurementSource* measured) {
  if (!o.Check()) throw std::invalid_argument("SimulateImu: ImuSimOptions::Check() failed");
  if (schedule.n_polls < 1 || !(schedule.interval_s > 0)) {
    throw std::invalid_argument("SimulateImu: need at least one poll and a positive interval");
  }
  // Child generators in a fixed order: clocks, noise per sensor, magnetometer.
  Rng clock_rng[2] = {ChildRng(rng), ChildRng(rng)};
  Rng noise_rng[2] = {ChildRng(rng), ChildRng(rng)};
  Rng mag_rng = ChildRng(rng);
  Rng wander_rng = ChildRng(rng);  // last: drawn from only when the wander is on

  const double T = schedule.interval_s;
  const int n_polls = schedule.n_polls;
  const double t_begin = -T, t_end = (n_polls - 1) * T;

  ImuSimulation sim;
  sim.polls.resize(size_t(n_polls));
  for (int k = 0; k < n_polls; ++k) {
    SimPoll& p = sim.polls[size_t(k)];
    p.index = k;
    p.frame = schedule.first_frame + uint32_t(k);
    p.seq = uint8_t((schedule.seq0 + k) % 256);
    p.t = k * T;
    p.ticks = TimeToTicks(p.t, schedule.tick0);
  }
  for (int d : schedule.dropped) {
    if (d >= 0 && d < n_polls) sim.polls[size_t(d)].dropped = true;
  }

  const double noise_density[2] = {o.accel_noise_density, o.gyro_noise_density};
  const double bias_rw[2] = {o.accel_bias_rw, o.gyro_bias_rw};
  const double bias0[2] = {o.accel_bias0_sigma, o.gyro_bias0_sigma};
  for (int s = 0; s < 2; ++s) {
    sim.clocks[size_t(s)] =
        DriftingClock::Random(o.rate_nominal_hz, o.rate_variation, o.rate_terms, o.rate_min_freq_hz,
                              o.rate_max_freq_hz, clock_rng[s]);
    const DriftingClock& clock = sim.clocks[size_t(s)];
    // Bursts b whose last sample (phase 8b + 7) is in (t_begin, t_end].
    auto end_time = [&](long long b) { return clock.TimeOfPhase(double(8 * b + 7)); };
    long long b0 = (long long)std::floor((clock.Phase(t_begin) - 7.0) / 8.0);
    while (end_time(b0) <= t_begin) ++b0;
    while (end_time(b0 - 1) > t_begin) --b0;
    long long b1 = (long long)std::floor((clock.Phase(t_end) - 7.0) / 8.0);
    while (end_time(b1 + 1) <= t_end) ++b1;
    while (end_time(b1) > t_end) --b1;

    const double wander_amp = s == kAccelSensor ? o.accel_bias_wander : o.gyro_bias_wander;
    if (wander_amp > 0 && !measured) {
      for (int a = 0; a < 3; ++a) {
        const double sign = Uniform01(wander_rng) < 0.5 ? -1.0 : 1.0;
        const double period = Uniform(wander_rng, o.wander_min_period_s, o.wander_max_period_s);
        sim.wander[size_t(s)].push_back({sign * wander_amp, period, Uniform(wander_rng, 0, 2 * M_PI)});
      }
    }
    // w(t) of the file comment, per axis.
    auto wander = [&](double t) {
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      for (size_t a = 0; a < sim.wander[size_t(s)].size(); ++a) {
        const auto& k = sim.wander[size_t(s)][a];
        w[Eigen::Index(a)] = k[0] * std::sin(2 * M_PI * t / k[1] + k[2]);
      }
      return w;
    };
    const double sigma = noise_density[s] * std::sqrt(o.rate_nominal_hz);
    Eigen::Vector3d bias = Gaussian3(noise_rng[s], bias0[s]);
    SensorSimStats& st = sim.stats[size_t(s)];
    st.bias_initial = bias;
    std::vector<SimSample>& out = sim.samples[size_t(s)];
    double t_prev = 0;
    for (long long b = b0; b <= b1; ++b) {
      if (progress && (b - b0) % 512 == 0) {
        progress(0.5 * s + 0.5 * double(b - b0) / double(std::max(1LL, b1 - b0 + 1)));
      }
      SimBurst burst;
      burst.sensor = s;
      burst.first = out.size();
      for (int i = 0; i < kSamplesPerBurst; ++i) {
        SimSample x;
        x.t = clock.TimeOfPhase(double(8 * b + i));
        const IdealImu ideal = IdealImuAt(trajectory.At(x.t));
        x.ideal = (s == kAccelSensor) ? ideal.accel : ideal.gyro;
        if (measured) {
          // A recording: its own noise and bias, nothing added.
          x.bias = measured->Bias(s, x.t);
          x.meas = measured->Measured(s, x.t);
          if (out.empty()) st.bias_initial = x.bias;
          bias = x.bias;
        } else {
          if (!out.empty()) bias += Gaussian3(noise_rng[s], bias_rw[s] * std::sqrt(x.t - t_prev));
          x.bias = sim.wander[size_t(s)].empty() ? bias : Eigen::Vector3d(bias + wander(x.t));
          if (out.empty()) st.bias_initial = x.bias;
          x.meas = x.ideal + x.bias + Gaussian3(noise_rng[s], sigma);
        }
        t_prev = x.t;
        Eigen::Vector3d raw;
        if (s == kAccelSensor) {
          raw = InvertAccel(k61, x.meas);
        } else if (!InvertGyro(k61, x.meas, &raw)) {
          throw std::runtime_error("SimulateImu: gyro K61 inversion did not converge at t = " +
                                   std::to_string(x.t));
        }
        x.raw = QuantizeRaw(raw, &st.n_clipped);
        out.push_back(x);
      }
      burst.t_last = out.back().t;
      burst.ticks = TimeToTicks(burst.t_last, schedule.tick0);
      int k = DeliveringPoll(burst.t_last, T);
      if (schedule.dropped_bursts_carry_over) {
        while (k >= 0 && k < n_polls && sim.polls[size_t(k)].dropped) ++k;
      }
      burst.poll = (k >= 0 && k < n_polls && !sim.polls[size_t(k)].dropped) ? k : -1;
      for (size_t j = burst.first; j < out.size(); ++j) out[j].poll = burst.poll;
      if (burst.poll >= 0) st.n_delivered += kSamplesPerBurst;
      sim.bursts.push_back(burst);
    }
    st.bias_final = out.empty() ? bias : out.back().bias;
  }
  std::stable_sort(sim.bursts.begin(), sim.bursts.end(),
                   [](const SimBurst& a, const SimBurst& b) { return a.t_last < b.t_last; });
  for (size_t i = 0; i < sim.bursts.size(); ++i) {
    const SimBurst& b = sim.bursts[i];
    if (b.poll >= 0) sim.polls[size_t(b.poll)].bursts.push_back(i);
  }
  for (const SimPoll& p : sim.polls) {
    if (p.dropped) continue;
    for (int s = 0; s < 2; ++s) {
      double newest = -1e300;
      for (size_t i : p.bursts)
        if (sim.bursts[i].sensor == s) newest = std::max(newest, sim.bursts[i].t_last);
      if (newest == -1e300) {
        ++sim.stats[size_t(s)].polls_without_burst;
      } else {
        sim.stats[size_t(s)].newest_age_max_s =
            std::max(sim.stats[size_t(s)].newest_age_max_s, p.t - newest);
      }
    }
  }

  // Magnetometer: the world field (random declination), rotated into B at
  // each poll, plus white noise.
  const double decl = Uniform(mag_rng, 0.0, 2.0 * M_PI);
  const double inc = o.mag_inclination_deg * M_PI / 180.0;
  sim.mag_field_W = o.mag_field_T * Eigen::Vector3d(std::cos(inc) * std::cos(decl),
                                                    std::cos(inc) * std::sin(decl), -std::sin(inc));
  for (SimPoll& p : sim.polls) {
    const BodyState st = trajectory.At(p.t);
    p.mag_ideal = st.R_W_B.inverse() * sim.mag_field_W;
    p.mag_meas = p.mag_ideal + Gaussian3(mag_rng, o.mag_noise_sigma);
    p.mag_raw = QuantizeRaw(InvertMag(k61, p.mag_meas), &sim.mag_clipped);
  }
  return sim;
}

}  // namespace pt::synth
