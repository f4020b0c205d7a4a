// Piecewise-constant distributions for importance sampling tabulated functions (pbrt-v4's
// PiecewiseConstant1D/2D): emission profiles, environment maps, light selection.
//
// The cdf is kept in double precision: with millions of pieces (a 4k environment map) a float
// cdf loses the small pieces' probabilities to round-off.
#pragma once

#include <algorithm>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/math/vector.h"

namespace nrlab {

/// A discrete distribution proportional to non-negative weights, sampled in constant time
/// (Walker's alias method with Vose's construction, as pbrt-v4's AliasTable): u picks one of n
/// equal bins, and the rest of u keeps the bin's own index or takes its alias. Where
/// Distribution1D's inversion costs a binary search over the cdf, this is one load and one
/// comparison (light selection: a choice per shading point among possibly millions of
/// emissive triangles). Weights that are all zero give the uniform distribution; an index of
/// weight 0 (or of a probability below float's range) is never returned. Negative or
/// non-finite weights are a bug of the caller (NR_CHECK).
class AliasTable {
 public:
  AliasTable() = default;
  explicit AliasTable(std::span<const float> weights);

  int size() const { return static_cast<int>(m_bins.size()); }
  /// An index with probability pmf(index), and that probability; u in [0, 1).
  std::pair<int, float> sample(float u) const {
    const float scaled = u * static_cast<float>(m_bins.size());
    const int i = std::min(static_cast<int>(scaled), size() - 1);
    const Bin& b = m_bins[static_cast<size_t>(i)];
    // scaled - i is exact and below 1, except where u * n rounded up to n (i clamped): bins
    // kept whole alias themselves, so that case stays in the bin too.
    const int index = scaled - static_cast<float>(i) < b.keep ? i : b.alias;
    return {index, m_bins[static_cast<size_t>(index)].pmf};
  }
  /// weight(index) / sum of the weights (1 / n each for all-zero weights).
  float pmf(int index) const { return m_bins[static_cast<size_t>(index)].pmf; }

  struct Bin {
    float keep = 1;  ///< the probability, within the bin, of keeping its own index
    float pmf = 0;
    int alias = 0;
  };
  /// The bins, for code that repeats sample() several lanes at a time.
  std::span<const Bin> bins() const { return m_bins; }

 private:
  std::vector<Bin> m_bins;
};

/// The density proportional to a non-negative step function with n equal-width pieces over
/// [min, max]. A function that is zero everywhere is sampled uniformly instead (integral()
/// still reports 0). Negative or non-finite values are a bug of the caller (NR_CHECK): code
/// that builds one from user data validates the data first and reports an InputError.
class Distribution1D {
 public:
  struct ContinuousSample {
    float x = 0;     ///< in [min, max)
    float pdf = 0;   ///< density at x with respect to x (integrates to 1 over [min, max])
    int offset = 0;  ///< the piece x lies in
  };
  struct DiscreteSample {
    int index = 0;         ///< the chosen piece, in [0, n)
    float pmf = 0;         ///< its probability
    float u_remapped = 0;  ///< where u fell within the piece, in [0, 1): a fresh sample
  };

  Distribution1D() = default;
  /// `f` holds n >= 1 values, non-negative and finite; needs min < max.
  explicit Distribution1D(std::span<const float> f, float min = 0, float max = 1);

  int size() const { return static_cast<int>(m_func.size()); }
  float min() const { return m_min; }
  float max() const { return m_max; }
  /// The integral of the function over [min, max] (0 for an all-zero function).
  double integral() const { return m_integral; }
  /// Whether the function was zero everywhere and is sampled uniformly.
  bool is_uniform_fallback() const { return m_integral == 0; }
  /// The n + 1 cdf values at the piece boundaries; cdf[0] = 0, cdf[n] = 1.
  std::span<const double> cdf() const { return m_cdf; }
  /// The function values given to the constructor.
  std::span<const float> func() const { return m_func; }

  /// Inverts the cdf at u in [0, 1). Pieces with zero value are never returned.
  ContinuousSample sample_continuous(float u) const;
  /// Chooses a piece with probability proportional to its value.
  DiscreteSample sample_discrete(float u) const;
  /// sample_discrete(u)'s index and pmf, without the remapped sample (two divisions fewer).
  std::pair<int, float> sample_index(float u) const;
  /// The density at x with respect to x (0 outside [min, max]).
  float pdf(float x) const;
  /// The piece containing x (clamped to [0, n)); sample_continuous() returns x with
  /// offset_of(x) == offset, so pdf(x) is the density it reported.
  int offset_of(float x) const;
  /// The probability of piece `index`.
  float pmf(int index) const;
  /// The u with sample_continuous(u).x == x (up to round-off), for x in [min, max]; for x in
  /// a zero-valued piece, the cdf there.
  float invert(float x) const;

  std::string to_string() const;

 private:
  /// The piece whose cdf interval [cdf[o], cdf[o+1]) contains u.
  int find_offset(double u) const;
  /// Up to this many cdf values, find_offset() scans instead of bisecting.
  static constexpr size_t kLinearSearchMax = 16;

  std::vector<float> m_func;
  std::vector<double> m_cdf;
  double m_integral = 0;
  float m_min = 0, m_max = 1;
};

/// A density on [0, 1]^2 proportional to a step function on an nu x nv grid: a marginal
/// distribution over the rows (y) times a conditional distribution within each row (x).
/// For an environment map in latitude-longitude form, give it luminance * sin(theta) per
/// pixel (the caller multiplies by sin(theta): the pixels of a row near a pole cover less
/// solid angle) and convert the returned area density to solid angle with
/// pdf / (2 pi^2 sin(theta)).
class Distribution2D {
 public:
  struct Sample {
    Vec2f p;        ///< in [0, 1)^2
    float pdf = 0;  ///< density per unit area of [0, 1]^2
  };

  /// `f` holds nu * nv values in row-major order: f[y * nu + x] covers
  /// [x / nu, (x + 1) / nu) x [y / nv, (y + 1) / nv).
  Distribution2D(std::span<const float> f, int nu, int nv);

  int nu() const { return m_nu; }
  int nv() const { return m_nv; }
  /// The integral of the function over [0, 1]^2.
  double integral() const { return m_marginal.integral(); }

  /// u.y chooses the row, u.x the point within it.
  Sample sample(Vec2f u) const;
  /// The density at p (0 outside [0, 1]^2).
  float pdf(Vec2f p) const;
  /// The u with sample(u).p == p (up to round-off).
  Vec2f invert(Vec2f p) const;

  const Distribution1D& marginal() const { return m_marginal; }
  const Distribution1D& conditional(int row) const {
    return m_conditional[static_cast<size_t>(row)];
  }

  std::string to_string() const;

 private:
  int m_nu = 0, m_nv = 0;
  std::vector<Distribution1D> m_conditional;
  Distribution1D m_marginal;
};

}  // namespace nrlab
