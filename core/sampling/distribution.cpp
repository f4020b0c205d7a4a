#include "core/sampling/distribution.h"

#include <algorithm>
#include <cmath>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/math/common.h"

namespace nrlab {

// --- Distribution1D --------------------------------------------------------------------------

AliasTable::AliasTable(std::span<const float> weights) {
  NR_CHECK_MSG(!weights.empty(), "AliasTable needs at least one weight");
  const size_t n = weights.size();
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    NR_CHECK_MSG(weights[i] >= 0 && std::isfinite(weights[i]),
                 "AliasTable: weight {} at index {} is negative or not finite", weights[i], i);
    sum += weights[i];
  }
  m_bins.resize(n);
  // Probabilities scaled by n (mean 1), in double; bins below 1 are topped up by an alias
  // from those above (Vose 1991).
  std::vector<double> scaled(n);
  std::vector<uint32_t> small, large;
  for (size_t i = 0; i < n; ++i) {
    const double p = sum > 0 ? weights[i] / sum : 1.0 / static_cast<double>(n);
    m_bins[i].pmf = static_cast<float>(p);
    m_bins[i].alias = static_cast<int>(i);  // a bin kept whole is its own alias
    scaled[i] = p * static_cast<double>(n);
    (scaled[i] < 1 ? small : large).push_back(static_cast<uint32_t>(i));
  }
  while (!small.empty() && !large.empty()) {
    const uint32_t s = small.back(), l = large.back();
    small.pop_back();
    m_bins[s].keep = static_cast<float>(scaled[s]);
    m_bins[s].alias = static_cast<int>(l);
    // l gives 1 - scaled[s] of its mass to bin s.
    scaled[l] -= 1 - scaled[s];
    if (scaled[l] < 1) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // What is left has scaled probability 1 up to round-off: kept whole.
  for (const uint32_t i : small) m_bins[i].keep = 1;
  for (const uint32_t i : large) m_bins[i].keep = 1;
  // Never return an index whose probability is 0 as a float: such a bin hands all of its
  // (negligible) mass to the most probable index.
  const auto best = static_cast<int>(
      std::max_element(m_bins.begin(), m_bins.end(),
                       [](const Bin& a, const Bin& b) { return a.pmf < b.pmf; }) -
      m_bins.begin());
  for (Bin& b : m_bins) {
    if (b.pmf == 0) {
      b.keep = 0;
      if (m_bins[static_cast<size_t>(b.alias)].pmf == 0) b.alias = best;
    } else if (b.keep < 1 && m_bins[static_cast<size_t>(b.alias)].pmf == 0) {
      b.keep = 1;
    }
  }
}

Distribution1D::Distribution1D(std::span<const float> f, float min, float max)
    : m_func(f.begin(), f.end()), m_min(min), m_max(max) {
  NR_CHECK_MSG(!f.empty(), "Distribution1D needs at least one value");
  NR_CHECK_MSG(min < max, "Distribution1D: empty domain [{}, {}]", min, max);
  const size_t n = m_func.size();
  for (size_t i = 0; i < n; ++i)
    NR_CHECK_MSG(m_func[i] >= 0 && std::isfinite(m_func[i]),
                 "Distribution1D: value {} at index {} is negative or not finite", m_func[i], i);

  // Running integral of the step function.
  const double width = (static_cast<double>(max) - min) / static_cast<double>(n);
  m_cdf.resize(n + 1);
  m_cdf[0] = 0;
  for (size_t i = 0; i < n; ++i) m_cdf[i + 1] = m_cdf[i] + m_func[i] * width;
  m_integral = m_cdf[n];

  // Normalize; an all-zero function becomes the uniform cdf.
  for (size_t i = 1; i <= n; ++i)
    m_cdf[i] =
        m_integral > 0 ? m_cdf[i] / m_integral : static_cast<double>(i) / static_cast<double>(n);
  m_cdf[n] = 1;  // exactly, so that every u < 1 falls inside some piece
}

int Distribution1D::find_offset(double u) const {
  // The last boundary at or below u; zero-width pieces before it are skipped automatically.
  // A few pieces (light selection in small scenes) are counted without branches: the number
  // of boundaries <= u is upper_bound's position, as the cdf is sorted.
  const size_t n = m_cdf.size();
  int o;
  if (n <= kLinearSearchMax) {
    o = -1;
    for (size_t i = 0; i < n; ++i) o += m_cdf[i] <= u ? 1 : 0;
  } else {
    auto it = std::upper_bound(m_cdf.begin(), m_cdf.end(), u);
    o = static_cast<int>(it - m_cdf.begin()) - 1;
  }
  return clamp(o, 0, size() - 1);
}

Distribution1D::ContinuousSample Distribution1D::sample_continuous(float u) const {
  const int o = find_offset(u);
  const auto so = static_cast<size_t>(o);
  // Position within the piece, then in the domain.
  double width = m_cdf[so + 1] - m_cdf[so];
  double du = width > 0 ? (u - m_cdf[so]) / width : 0;
  double t = (o + du) / size();
  auto x = static_cast<float>(m_min + t * (static_cast<double>(m_max) - m_min));
  // Rounding to float can move x across a piece boundary (or onto max, outside the half-open
  // domain); step back into piece o so that pdf(x) agrees with the returned density.
  x = std::min(x, next_float_down(m_max));
  while (offset_of(x) < o) x = next_float_up(x);
  while (offset_of(x) > o) x = next_float_down(x);
  return {x, pmf(o) * static_cast<float>(size() / (static_cast<double>(m_max) - m_min)), o};
}

Distribution1D::DiscreteSample Distribution1D::sample_discrete(float u) const {
  const int o = find_offset(u);
  const auto so = static_cast<size_t>(o);
  double width = m_cdf[so + 1] - m_cdf[so];
  double du = width > 0 ? (u - m_cdf[so]) / width : 0;
  // The remapped sample is a quotient of nearby values; keep it inside [0, 1).
  return {o, static_cast<float>(width), clamp(static_cast<float>(du), 0.f, kOneMinusEpsilon)};
}

std::pair<int, float> Distribution1D::sample_index(float u) const {
  const int o = find_offset(u);
  const auto so = static_cast<size_t>(o);
  return {o, static_cast<float>(m_cdf[so + 1] - m_cdf[so])};
}

float Distribution1D::pmf(int index) const {
  NR_DCHECK(index, >=, 0);
  NR_DCHECK(index, <, size());
  const auto i = static_cast<size_t>(index);
  return static_cast<float>(m_cdf[i + 1] - m_cdf[i]);
}

int Distribution1D::offset_of(float x) const {
  double t = (static_cast<double>(x) - m_min) / (static_cast<double>(m_max) - m_min);
  return clamp(static_cast<int>(std::floor(t * size())), 0, size() - 1);
}

float Distribution1D::pdf(float x) const {
  if (!(x >= m_min && x <= m_max)) return 0.f;
  return pmf(offset_of(x)) * static_cast<float>(size() / (static_cast<double>(m_max) - m_min));
}

float Distribution1D::invert(float x) const {
  double t = (static_cast<double>(x) - m_min) / (static_cast<double>(m_max) - m_min) * size();
  t = clamp(t, 0.0, static_cast<double>(size()));
  int o = std::min(static_cast<int>(t), size() - 1);
  const auto so = static_cast<size_t>(o);
  double u = m_cdf[so] + (t - o) * (m_cdf[so + 1] - m_cdf[so]);
  // x = max maps to u = 1, outside the half-open unit interval.
  return std::min(static_cast<float>(u), kOneMinusEpsilon);
}

std::string Distribution1D::to_string() const {
  return format("Distribution1D[n={}, domain=[{}, {}], integral={}{}]", size(), m_min, m_max,
                m_integral, is_uniform_fallback() ? ", uniform fallback" : "");
}

// --- Distribution2D --------------------------------------------------------------------------

Distribution2D::Distribution2D(std::span<const float> f, int nu, int nv) : m_nu(nu), m_nv(nv) {
  NR_CHECK(nu, >=, 1);
  NR_CHECK(nv, >=, 1);
  NR_CHECK(f.size(), ==, static_cast<size_t>(nu) * static_cast<size_t>(nv));
  // One conditional per row, then the marginal over the rows' integrals.
  m_conditional.reserve(static_cast<size_t>(nv));
  std::vector<float> row_integrals(static_cast<size_t>(nv));
  for (int v = 0; v < nv; ++v) {
    m_conditional.emplace_back(
        f.subspan(static_cast<size_t>(v) * static_cast<size_t>(nu), static_cast<size_t>(nu)));
    row_integrals[static_cast<size_t>(v)] = static_cast<float>(m_conditional.back().integral());
  }
  m_marginal = Distribution1D(row_integrals);
}

Distribution2D::Sample Distribution2D::sample(Vec2f u) const {
  auto y = m_marginal.sample_continuous(u.y);
  auto x = m_conditional[static_cast<size_t>(y.offset)].sample_continuous(u.x);
  return {{x.x, y.x}, x.pdf * y.pdf};
}

float Distribution2D::pdf(Vec2f p) const {
  if (!(p.x >= 0 && p.x <= 1 && p.y >= 0 && p.y <= 1)) return 0.f;
  int v = m_marginal.offset_of(p.y);
  return m_marginal.pdf(p.y) * m_conditional[static_cast<size_t>(v)].pdf(p.x);
}

Vec2f Distribution2D::invert(Vec2f p) const {
  int v = m_marginal.offset_of(p.y);
  return {m_conditional[static_cast<size_t>(v)].invert(p.x), m_marginal.invert(p.y)};
}

std::string Distribution2D::to_string() const {
  return format("Distribution2D[{}x{}, integral={}]", nu(), nv(), integral());
}

}  // namespace nrlab
