// Small deterministic RNG (xoshiro256**, splitmix64 seeding) used everywhere randomness
// matters for reproducibility: simulator, replay sampling, policy noise, initialisation.
// Its whole state is four words, so checkpoints can save and restore it exactly.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace cemrrl {

// A 64-bit seed for stream `stream` of a run seeded `seed`: the splitmix64 finaliser over a
// mix of both words, so every consumer (env, noise, replay, ...) draws an independent stream
// from one run seed.
inline uint64_t DeriveSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed ^ (0x9e3779b97f4a7c15ULL * (stream + 1));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class Rng {
 public:
  using State = std::array<uint64_t, 4>;
  explicit Rng(uint64_t seed = 0) { Seed(seed); }

  void Seed(uint64_t seed) {
    uint64_t z = seed;
    for (auto& w : s_) w = SplitMix(&z);
    have_spare_ = false;
  }
  // Next 64 random bits.
  uint64_t Next() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift, negligible bias for our n).
  uint64_t UniformInt(uint64_t n) {
    __extension__ using U128 = unsigned __int128;
    return static_cast<uint64_t>((static_cast<U128>(Next()) * n) >> 64);
  }
  // Standard normal (Marsaglia polar method, caches the second value).
  double Normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = Uniform(-1.0, 1.0);
      v = Uniform(-1.0, 1.0);
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    have_spare_ = true;
    return u * m;
  }
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }

  // Full state, for checkpoints (the cached normal is part of it).
  struct Snapshot {
    State s;
    bool have_spare;
    double spare;
  };
  Snapshot snapshot() const { return {s_, have_spare_, spare_}; }
  void restore(const Snapshot& snap) {
    s_ = snap.s;
    have_spare_ = snap.have_spare;
    spare_ = snap.spare;
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix(uint64_t* z) {
    uint64_t r = (*z += 0x9e3779b97f4a7c15ULL);
    r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
    return r ^ (r >> 31);
  }
  State s_{};
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace cemrrl
