// Standard normal samples from a 64-bit engine by the ziggurat method (Marsaglia and Tsang,
// 2000, 128 layers, in Doornik's 2005 double-precision form): one engine call and one table
// compare in ~98.8 % of draws, so a sample costs a few ns instead of the ~25 ns of
// std::normal_distribution's polar method with its logarithm. No state besides the engine's.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace amfce {

class Ziggurat {
 public:
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;          // start of the tail
  static constexpr double kV = 9.91256303526217e-3;     // area of each layer

  /// The tables (built once, on first use).
  static const Ziggurat& tables() {
    static const Ziggurat z;
    return z;
  }

  template <class Engine>
  double operator()(Engine& rng) const {
    while (true) {
      const std::uint64_t b = rng();
      const int i = static_cast<int>(b & (kLayers - 1));
      const double u = 2.0 * unit(b) - 1.0;  // in [-1, 1), from bits 11..63
      if (std::fabs(u) < ratio_[static_cast<std::size_t>(i)]) return u * x_[static_cast<std::size_t>(i)];
      if (i == 0) return tail(rng, u < 0.0);
      const double xi = x_[static_cast<std::size_t>(i)], xi1 = x_[static_cast<std::size_t>(i + 1)];
      const double x = u * xi;
      const double f0 = std::exp(-0.5 * (xi * xi - x * x));
      const double f1 = std::exp(-0.5 * (xi1 * xi1 - x * x));
      if (f1 + unit(rng()) * (f0 - f1) < 1.0) return x;
    }
  }

 private:
  Ziggurat() {
    const double f = std::exp(-0.5 * kR * kR);
    x_[0] = kV / f;
    x_[1] = kR;
    for (int i = 2; i < kLayers; ++i) {
      const double xp = x_[static_cast<std::size_t>(i - 1)];
      x_[static_cast<std::size_t>(i)] = std::sqrt(-2.0 * std::log(kV / xp + std::exp(-0.5 * xp * xp)));
    }
    x_[kLayers] = 0.0;
    for (int i = 0; i < kLayers; ++i)
      ratio_[static_cast<std::size_t>(i)] = x_[static_cast<std::size_t>(i + 1)] / x_[static_cast<std::size_t>(i)];
  }
  static double unit(std::uint64_t b) { return static_cast<double>(b >> 11) * 0x1.0p-53; }  // [0, 1)
  template <class Engine>
  static double tail(Engine& rng, bool negative) {
    double x = 0.0, y = 0.0;
    do {
      x = std::log(1.0 - unit(rng())) / kR;  // <= 0
      y = std::log(1.0 - unit(rng()));
    } while (-2.0 * y < x * x);
    return negative ? x - kR : kR - x;
  }
  std::array<double, kLayers + 1> x_{};
  std::array<double, kLayers> ratio_{};
};

/// xoshiro256++ (Blackman and Vigna, "Scrambled linear pseudorandom number generators", 2021):
/// 256 bits of state (32 bytes, against std::mt19937_64's 2.5 kB per sensor), period 2^256 - 1,
/// about 1 ns a draw; seeded by splitmix64 as its authors recommend. A UniformRandomBitGenerator.
class Xoshiro256pp {
 public:
  using result_type = std::uint64_t;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  void seed(std::uint64_t x) {
    for (std::uint64_t& w : s_) {  // splitmix64: never an all-zero state
      x += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = x;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      w = z ^ (z >> 31);
    }
  }
  result_type operator()() {
    const std::uint64_t r = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{1, 2, 3, 4};
};

/// An xoshiro256++ engine with ziggurat normals: the random source every sensor owns.
class NoiseSource {
 public:
  void seed(std::uint64_t s) {
    rng_.seed(s);
    zig_ = &Ziggurat::tables();
  }
  double normal() { return (*zig_)(rng_); }
  /// Uniform in [-1, 1).
  double symmetric() { return 2.0 * (static_cast<double>(rng_() >> 11) * 0x1.0p-53) - 1.0; }

 private:
  Xoshiro256pp rng_{};
  const Ziggurat* zig_ = &Ziggurat::tables();
};

}  // namespace amfce
