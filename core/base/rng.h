// Deterministic random streams. A stream is keyed by (job seed, task, batch), never by worker
// thread, so a result does not depend on the number of workers or the order tasks run in.
// Generator: xoshiro256** (Blackman & Vigna 2018), state filled by SplitMix64 from a hash of the key.
// Thread safety: an Rng is a value; one per batch, not shared.
#pragma once

#include <cstdint>

namespace weft {

// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
constexpr uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class Rng {
 public:
  // The stream for (seed, task, batch). Distinct keys give statistically independent streams.
  Rng(uint64_t seed, uint64_t task, uint64_t batch) {
    uint64_t k = Mix64(Mix64(Mix64(seed) ^ task) ^ (batch * 0xd1b54a32d192ed03ULL));
    for (auto& s : s_) {
      k += 0x9e3779b97f4a7c15ULL;
      s = Mix64(k);
    }
  }
  explicit Rng(uint64_t seed) : Rng(seed, 0, 0) {}

  uint64_t NextU64() {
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
  // Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  // Uniform in (0, 1]: safe to take the logarithm of.
  double UniformOpenZero() { return static_cast<double>((NextU64() >> 11) + 1) * 0x1.0p-53; }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift, tiny bias below 2^-32 for n < 2^32).
  uint32_t UniformInt(uint32_t n) {
    return static_cast<uint32_t>(((NextU64() >> 32) * static_cast<uint64_t>(n)) >> 32);
  }

 private:
  static constexpr uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace weft
