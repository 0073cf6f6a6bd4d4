#pragma once
// The random generator that the ABT solver passes to every model call. All randomness of a
// planning step flows through one generator owned by the solver, so a seed fixes the whole
// search (the solver's own choices and every simulated transition).

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace merge::abt {
namespace internal {

// Layers of the ziggurat for the standard normal (G. Marsaglia, W. W. Tsang, "The Ziggurat
// Method for Generating Random Variables", J. Stat. Software 5(8), 2000: 128 layers, base
// strip r = 3.442619855899, layer area v = 9.91256303526217e-3). k: the integer threshold below
// which a draw lies in the layer's rectangle, w: the scale from a signed 32-bit integer to x,
// f: the density exp(-x^2/2) at the layer's edge.
struct ZigguratTables {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;
  std::array<std::uint32_t, kLayers> k{};
  std::array<double, kLayers> w{};
  std::array<double, kLayers> f{};
};

inline ZigguratTables MakeZigguratTables() {
  ZigguratTables t;
  constexpr double m1 = 2147483648.0;  // 2^31
  constexpr double v = 9.91256303526217e-3;
  double dn = ZigguratTables::kR, tn = dn;
  const double q = v / std::exp(-0.5 * dn * dn);
  t.k[0] = static_cast<std::uint32_t>((dn / q) * m1);
  t.k[1] = 0;
  t.w[0] = q / m1;
  t.w[127] = dn / m1;
  t.f[0] = 1.0;
  t.f[127] = std::exp(-0.5 * dn * dn);
  for (int i = 126; i >= 1; --i) {
    dn = std::sqrt(-2.0 * std::log(v / dn + std::exp(-0.5 * dn * dn)));
    t.k[static_cast<std::size_t>(i + 1)] = static_cast<std::uint32_t>((dn / tn) * m1);
    tn = dn;
    t.f[static_cast<std::size_t>(i)] = std::exp(-0.5 * dn * dn);
    t.w[static_cast<std::size_t>(i)] = dn / m1;
  }
  return t;
}

inline const ZigguratTables kZiggurat = MakeZigguratTables();

}  // namespace internal

/// xoshiro256** (Blackman & Vigna, "Scrambled linear pseudorandom number generators", 2021):
/// 32 bytes of state, a few cycles per number. Satisfies std::uniform_random_bit_generator, so
/// the <random> distributions work with it; the members below are faster shortcuts.
class Rng {
 public:
  using result_type = std::uint64_t;

  /// Seeds the state from one 64-bit value through splitmix64 (never an all-zero state).
  explicit Rng(std::uint64_t seed = 0) { Seed(seed); }
  /// Seeds the state from a std::seed_seq (the project's per-run stream convention).
  explicit Rng(std::seed_seq& seq) {
    std::uint32_t words[8];
    seq.generate(words, words + 8);
    for (int i = 0; i < 4; ++i) {
      s_[i] = (std::uint64_t{words[2 * i]} << 32) | words[2 * i + 1];
    }
    if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = 1;
  }

  void Seed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& word : s_) {
      x += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = x;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      word = z ^ (z >> 31);
    }
  }

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  result_type operator()() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  /// Uniform integer in [0, n) for n >= 1, unbiased (Lemire's multiply-and-reject).
  std::uint32_t UniformInt(std::uint32_t n) {
    std::uint64_t m = (operator()() >> 32) * n;
    auto low = static_cast<std::uint32_t>(m);
    if (low < n) {
      const std::uint32_t threshold = (0u - n) % n;
      while (low < threshold) {
        m = (operator()() >> 32) * n;
        low = static_cast<std::uint32_t>(m);
      }
    }
    return static_cast<std::uint32_t>(m >> 32);
  }

  /// Uniform double in [0, 1) with 53 random bits.
  double Uniform01() { return static_cast<double>(operator()() >> 11) * 0x1.0p-53; }

  /// Uniform double in (0, 1): never 0 (for logarithms).
  double UniformOpen01() { return (static_cast<double>(operator()() >> 11) + 0.5) * 0x1.0p-53; }

  /// True with probability p.
  bool Bernoulli(double p) { return Uniform01() < p; }

  /// Standard normal sample by the ziggurat method (Marsaglia & Tsang 2000; see
  /// internal::ZigguratTables). One 64-bit draw decides ~99 % of samples: its low 7 bits pick
  /// the layer and its high 32 bits the signed position, so the two never share bits (the
  /// original's known flaw). The rest take the wedge test or the exact tail beyond r. About four
  /// times cheaper than the polar method, which the model's noise (a few normals per vehicle and
  /// step, tens of millions per second) made a fifth of the search's time.
  double Gaussian() {
    const internal::ZigguratTables& z = internal::kZiggurat;
    for (;;) {
      const std::uint64_t bits = operator()();
      const auto layer = static_cast<std::size_t>(bits & 127u);
      const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(bits >> 32));
      const std::uint32_t magnitude =
          hz < 0 ? static_cast<std::uint32_t>(-static_cast<std::int64_t>(hz))
                 : static_cast<std::uint32_t>(hz);
      const double x = static_cast<double>(hz) * z.w[layer];
      if (magnitude < z.k[layer]) return x;
      if (layer == 0) {  // the tail beyond r (Marsaglia 1964)
        double tail, y;
        do {
          tail = -std::log(UniformOpen01()) / internal::ZigguratTables::kR;
          y = -std::log(UniformOpen01());
        } while (y + y < tail * tail);
        return hz > 0 ? internal::ZigguratTables::kR + tail
                      : -internal::ZigguratTables::kR - tail;
      }
      if (z.f[layer] + Uniform01() * (z.f[layer - 1] - z.f[layer]) < std::exp(-0.5 * x * x)) {
        return x;
      }
    }
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  std::uint64_t s_[4];
};

}  // namespace merge::abt
