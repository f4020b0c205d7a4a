// Every registered sampler: values in [0, 1), determinism whatever the order and thread count,
// distinct pixels, dimension bookkeeping, config errors; per-sampler stratification.
#include <algorithm>
#include <set>
#include <vector>

#include "core/base/parallel.h"
#include "core/config/config.h"
#include "core/sampling/lowdiscrepancy.h"
#include "core/sampling/sampler.h"
#include "core/sampling/samplers.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

Config parse(const std::string& yaml) {
  return Config::parse(yaml, "test.yaml", "sampler");
}

std::unique_ptr<Sampler> make(const std::string& type, int spp, uint64_t seed = 0) {
  return create_sampler(parse(format("type: {}\nspp: {}\nseed: {}\n", type, spp, seed)));
}

/// The first draws of one pixel sample in a fixed pattern of 1D and 2D requests
/// (dimensions 0..1 for the pixel, then 2..15).
std::vector<float> draws(Sampler& s, Vec2i pixel, int index) {
  s.start_pixel_sample(pixel, index);
  std::vector<float> out;
  Vec2f p = s.get_pixel_2d();
  out.insert(out.end(), {p.x, p.y});
  for (int k = 0; k < 4; ++k) {
    out.push_back(s.get_1d());
    Vec2f q = s.get_2d();
    out.insert(out.end(), {q.x, q.y});
  }
  out.push_back(s.get_1d());
  out.push_back(s.get_1d());
  return out;
}

TEST(Samplers, RegistryHasTheBuiltins) {
  auto names = sampler_registry().names();
  for (const char* n : {"halton", "independent", "sobol", "stratified"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  EXPECT_NE(create_sampler(Config())->to_string().find("IndependentSampler[spp=16"),
            std::string::npos);
}

TEST(Samplers, ValuesAreInTheUnitInterval) {
  for (const auto& name : sampler_registry().names()) {
    for (int spp : {1, 7, 16, 64}) {
      auto s = make(name, spp, 3);
      for (int px = -2; px < 6; ++px) {
        for (int i = 0; i < spp; ++i) {
          for (float v : draws(*s, {px, 2 * px + 1}, i)) {
            ASSERT_GE(v, 0.f) << name;
            ASSERT_LT(v, 1.f) << name;
          }
        }
      }
    }
  }
}

TEST(Samplers, DeterministicForAnyOrderAndThreadCount) {
  constexpr int kSpp = 16, kWidth = 8, kHeight = 6, kPixels = kWidth * kHeight;
  const int saved_threads = num_threads();
  for (const auto& name : sampler_registry().names()) {
    auto proto = make(name, kSpp, 5);
    // Reference: one sampler, pixels and samples in order.
    std::vector<std::vector<float>> reference;
    for (int p = 0; p < kPixels; ++p)
      for (int i = 0; i < kSpp; ++i)
        reference.push_back(draws(*proto, {p % kWidth, p / kWidth}, i));
    // The same values visited in reverse order by one reused sampler.
    auto reversed = proto->clone();
    for (int k = kPixels * kSpp - 1; k >= 0; --k) {
      int p = k / kSpp, i = k % kSpp;
      ASSERT_EQ(draws(*reversed, {p % kWidth, p / kWidth}, i), reference[static_cast<size_t>(k)])
          << name;
    }
    // From parallel_for with 1 and 2 threads, a clone per thread, pixels handed out in chunks.
    for (int threads : {1, 2}) {
      set_num_threads(threads);
      std::vector<std::vector<float>> result(reference.size());
      std::vector<std::unique_ptr<Sampler>> per_thread;
      for (int t = 0; t < num_threads(); ++t) per_thread.push_back(proto->clone());
      parallel_for(kPixels, 1, [&](int64_t begin, int64_t end, int thread) {
        for (int64_t p = begin; p < end; ++p)
          for (int i = kSpp - 1; i >= 0; --i)
            result[static_cast<size_t>(p * kSpp + i)] =
                draws(*per_thread[static_cast<size_t>(thread)],
                      {static_cast<int>(p % kWidth), static_cast<int>(p / kWidth)}, i);
      });
      EXPECT_EQ(result, reference) << name << " with " << threads << " threads";
    }
    // A sampler built from the same config reproduces them; another seed does not.
    EXPECT_EQ(draws(*make(name, kSpp, 5), {3, 2}, 7), reference[(2 * kWidth + 3) * kSpp + 7])
        << name;
    EXPECT_NE(draws(*make(name, kSpp, 6), {3, 2}, 7), reference[(2 * kWidth + 3) * kSpp + 7])
        << name;
  }
  set_num_threads(saved_threads);
}

TEST(Samplers, DifferentPixelsAndSamplesGetDifferentValues) {
  for (const auto& name : sampler_registry().names()) {
    auto s = make(name, 16);
    std::set<std::vector<float>> seen;
    int total = 0;
    for (int x = 0; x < 16; ++x)
      for (int y = 0; y < 16; ++y)
        for (int i = 0; i < 16; i += 5, ++total) seen.insert(draws(*s, {x, y}, i));
    EXPECT_EQ(static_cast<int>(seen.size()), total) << name;
    // Dimensions differ from each other within a sample as well.
    auto d = draws(*s, {1, 1}, 0);
    EXPECT_EQ(std::set<float>(d.begin(), d.end()).size(), d.size()) << name;
  }
}

TEST(Samplers, StartDimensionSkipsAheadAndPixelPositionIsFixed) {
  for (const auto& name : sampler_registry().names()) {
    auto s = make(name, 8, 1);
    // Sequential 1D draws from dimension 2 ...
    s->start_pixel_sample({4, 5}, 3);
    Vec2f pixel = s->get_pixel_2d();
    std::vector<float> seq;
    for (int d = 2; d < 12; ++d) seq.push_back(s->get_1d());
    // ... equal draws started directly at each dimension, and the pixel position is the same
    // whatever was drawn before it.
    for (int d = 2; d < 12; ++d) {
      s->start_pixel_sample({4, 5}, 3, d);
      EXPECT_EQ(s->get_1d(), seq[static_cast<size_t>(d - 2)]) << name << " dimension " << d;
      EXPECT_EQ(s->get_pixel_2d(), pixel) << name;
    }
    // Dimensions 0 and 1 are the pixel's: a start below 2 begins at 2.
    s->start_pixel_sample({4, 5}, 3, 1);
    EXPECT_EQ(s->get_1d(), seq[0]) << name;
    // A 2D draw takes two dimensions.
    s->start_pixel_sample({4, 5}, 3);
    s->get_2d();
    float after_2d = s->get_1d();
    s->start_pixel_sample({4, 5}, 3, 4);
    EXPECT_EQ(s->get_1d(), after_2d) << name;
  }
}

TEST(Samplers, ConfigErrors) {
  NR_EXPECT_THROW_MSG(
      create_sampler(parse("type: sobl\n")), ConfigError,
      "test.yaml:1:7: key 'type': unknown sampler 'sobl' (did you mean 'sobol'?); known: "
      "halton, independent, sobol, stratified");
  NR_EXPECT_THROW_MSG(create_sampler(parse("spp: 0\n")), ConfigError,
                      "key 'spp': samples per pixel must be positive, got 0");
  NR_EXPECT_THROW_MSG(create_sampler(parse("type: halton\nspp: -4\n")), ConfigError, "got -4");
  NR_EXPECT_THROW_MSG(create_sampler(parse("spp: 2.5\n")), ConfigError, "expected an integer");
  NR_EXPECT_THROW_MSG(create_sampler(parse("seed: -1\n")), ConfigError, "non-negative integer");
  NR_EXPECT_THROW_MSG(create_sampler(parse("type: stratified\njitter: maybe\n")), ConfigError,
                      "expected true or false");
  // A key only another sampler reads is reported as unused.
  Config c = parse("type: halton\njitter: false\n");
  create_sampler(c);
  NR_EXPECT_THROW_MSG(c.check_unused(), ConfigError, "key 'jitter'");
  Config ok = parse("type: stratified\njitter: false\nspp: 4\nseed: 2\n");
  EXPECT_EQ(create_sampler(ok)->to_string(),
            "StratifiedSampler[spp=4 (2x2), seed=2, jitter=false]");
  EXPECT_NO_THROW(ok.check_unused());
}

TEST(StratifiedSampler, GridIsTheMostSquareFactorization) {
  for (auto [spp, x, y] :
       {std::tuple{1, 1, 1}, {16, 4, 4}, {12, 3, 4}, {7, 1, 7}, {18, 3, 6}, {64, 8, 8}}) {
    StratifiedSampler s({spp, 0}, true);
    EXPECT_EQ(s.x_strata(), x) << spp;
    EXPECT_EQ(s.y_strata(), y) << spp;
  }
}

TEST(StratifiedSampler, EveryStratumGetsExactlyOneSample) {
  for (bool jitter : {true, false}) {
    for (int spp : {1, 6, 16, 25, 7}) {
      StratifiedSampler s({spp, 9}, jitter);
      const int nx = s.x_strata(), ny = s.y_strata();
      for (int px = 0; px < 8; ++px) {
        // Per draw: the pixel position, a 1D and a 2D dimension.
        std::vector<int> pixel(static_cast<size_t>(spp), 0), one(static_cast<size_t>(spp), 0),
            two(static_cast<size_t>(spp), 0);
        for (int i = 0; i < spp; ++i) {
          s.start_pixel_sample({px, 3}, i);
          auto cell = [&](Vec2f p) {
            return static_cast<size_t>(static_cast<int>(p.y * static_cast<float>(ny)) * nx +
                                       static_cast<int>(p.x * static_cast<float>(nx)));
          };
          Vec2f p = s.get_pixel_2d();
          ++pixel[cell(p)];
          ++one[static_cast<size_t>(s.get_1d() * static_cast<float>(spp))];
          Vec2f q = s.get_2d();
          ++two[cell(q)];
          if (!jitter) {
            // Without jitter every point is a stratum centre.
            EXPECT_FLOAT_EQ(p.x * static_cast<float>(nx) - std::floor(p.x * static_cast<float>(nx)),
                            0.5f);
            EXPECT_FLOAT_EQ(q.y * static_cast<float>(ny) - std::floor(q.y * static_cast<float>(ny)),
                            0.5f);
          }
        }
        for (int k = 0; k < spp; ++k) {
          EXPECT_EQ(pixel[static_cast<size_t>(k)], 1) << "spp " << spp << " pixel " << px;
          EXPECT_EQ(one[static_cast<size_t>(k)], 1) << "spp " << spp << " pixel " << px;
          EXPECT_EQ(two[static_cast<size_t>(k)], 1) << "spp " << spp << " pixel " << px;
        }
      }
    }
  }
  StratifiedSampler s({4, 0}, true);
  NR_EXPECT_THROW_MSG(s.start_pixel_sample({0, 0}, 4), InternalError,
                      "sample_index < m_config.spp");
}

TEST(StratifiedSampler, DimensionsUseDifferentPermutations) {
  // With one shared permutation, dimension 2 and 3 would put sample i in the same stratum in
  // both; count pixels where that happens for every sample.
  StratifiedSampler s({16, 0}, true);
  int identical = 0;
  for (int px = 0; px < 32; ++px) {
    bool same = true;
    for (int i = 0; i < 16; ++i) {
      s.start_pixel_sample({px, 0}, i);
      int a = static_cast<int>(s.get_1d() * 16), b = static_cast<int>(s.get_1d() * 16);
      same = same && a == b;
    }
    identical += same;
  }
  EXPECT_EQ(identical, 0);
}

TEST(SobolSampler, PowerOfTwoSppGivesA02NetPerPixelAndDimension) {
  for (int m : {0, 2, 4, 6}) {
    const int spp = 1 << m;
    SobolSampler s({spp, 4});
    for (int px = 0; px < 4; ++px) {
      std::vector<Vec2f> pixel, second;
      for (int i = 0; i < spp; ++i) {
        s.start_pixel_sample({px, px}, i);
        pixel.push_back(s.get_pixel_2d());
        s.get_1d();
        second.push_back(s.get_2d());
      }
      for (const auto* pts : {&pixel, &second}) {
        for (int j = 0; j <= m; ++j) {
          std::vector<int> count(static_cast<size_t>(spp), 0);
          for (const Vec2f& p : *pts)
            ++count[static_cast<size_t>(static_cast<int>(p.y * static_cast<float>(1 << (m - j))) *
                                            (1 << j) +
                                        static_cast<int>(p.x * static_cast<float>(1 << j)))];
          EXPECT_EQ(std::count(count.begin(), count.end(), 1), spp) << "m " << m << " j " << j;
        }
      }
    }
  }
}

/// The sobol sampler's values written out with the public building blocks, the way they are
/// defined (the sampler computes them with the redundant bit reversals removed).
struct ReferenceSobol {
  int spp;
  uint64_t seed;
  uint64_t pixel_hash = 0;
  uint32_t index = 0;

  void start(Vec2i pixel, int i) {
    pixel_hash = hash(pixel, seed);
    index = static_cast<uint32_t>(i);
  }
  /// One hash per draw; its halves and the high half of its product with an odd constant
  /// are the keys.
  uint64_t dimension_hash(int d) const {
    return mix_bits(pixel_hash ^ (static_cast<uint64_t>(d) * 0x9e3779b97f4a7c15ull));
  }
  static uint32_t key_x(uint64_t h) { return static_cast<uint32_t>(h >> 32); }
  static uint32_t key_y(uint64_t h) {
    return static_cast<uint32_t>((h * 0xd1342543de82ef95ull) >> 32);
  }
  uint32_t shuffled(uint64_t h) const {
    const auto n = static_cast<uint32_t>(spp);
    if (n == 1) return 0;
    if ((n & (n - 1)) == 0) {
      const int m = __builtin_ctz(n);
      return fast_owen_scramble_keyed(index << (32 - m), static_cast<uint32_t>(h)) >> (32 - m);
    }
    return permutation_element(index, n, h);
  }
  Vec2f sample_2d(int d) const {
    const uint64_t h = dimension_hash(d);
    const uint32_t i = shuffled(h);
    return {sobol_sample_keyed(i, 0, key_x(h)), sobol_sample_keyed(i, 1, key_y(h))};
  }
  float sample_1d(int d) const {
    const uint64_t h = dimension_hash(d);
    return sobol_sample_keyed(shuffled(h), 0, key_x(h));
  }
};

TEST(SobolSampler, MatchesItsDefinitionBitForBit) {
  for (int spp : {1, 2, 8, 64, 1024, 3, 6, 100}) {
    for (uint64_t seed : {0ull, 7ull}) {
      SobolSampler s({spp, seed});
      ReferenceSobol ref{spp, seed};
      for (Vec2i pixel : {Vec2i(0, 0), Vec2i(5, 3), Vec2i(511, 200)}) {
        for (int i : {0, spp / 3, spp / 2, spp - 1}) {
          s.start_pixel_sample(pixel, i);
          ref.start(pixel, i);
          const Vec2f p = s.get_pixel_2d(), p_ref = ref.sample_2d(0);
          ASSERT_EQ(p.x, p_ref.x);
          ASSERT_EQ(p.y, p_ref.y);
          for (int d = 2; d < 40; d += 3) {
            ASSERT_EQ(s.get_1d(), ref.sample_1d(d)) << "spp " << spp << " dimension " << d;
            const Vec2f q = s.get_2d(), q_ref = ref.sample_2d(d + 1);
            ASSERT_EQ(q.x, q_ref.x) << "spp " << spp << " dimension " << d + 1;
            ASSERT_EQ(q.y, q_ref.y) << "spp " << spp << " dimension " << d + 2;
          }
        }
      }
    }
  }
}

TEST(SobolSampler, DrawsAheadForManySamplesAreItsOwnDraws) {
  // The batched draws (eight lanes at a time with AVX-512) against get_1d/get_2d one sample at
  // a time: every spp kind (1, powers of two, others), counts that leave a tail, and a batch
  // whose samples are at different dimensions (the lanes then fall back).
  const std::vector<int> pattern = {1, 2, 1, 2, 1};
  for (int spp : {1, 2, 16, 1024, 6}) {
    const SobolSampler prototype({spp, 3});
    for (size_t n : {size_t{1}, size_t{8}, size_t{21}}) {
      for (bool mixed : {false, true}) {
        std::vector<std::unique_ptr<Sampler>> owned;
        std::vector<Sampler*> samplers;
        for (size_t k = 0; k < n; ++k) {
          owned.push_back(prototype.clone());
          owned.back()->start_pixel_sample({static_cast<int>(k * 37 % 512), static_cast<int>(k)},
                                           static_cast<int>(k * 7 % static_cast<size_t>(spp)),
                                           mixed && k % 3 == 1 ? 9 : 5);
          samplers.push_back(owned.back().get());
        }
        // `which` picks the samplers and their order (here: all, reversed).
        std::vector<uint32_t> which;
        for (size_t k = n; k-- > 0;) which.push_back(static_cast<uint32_t>(k));
        const size_t stride = which.size() + 3;
        std::vector<float> out(7 * stride, -1.f);
        SobolSampler::draw_ahead(samplers, which, pattern, out.data(), stride);
        for (size_t k = 0; k < which.size(); ++k) {
          // The pattern's draws (1D, 2D, 1D, 2D, 1D) on a clone, one at a time.
          std::unique_ptr<Sampler> t = samplers[which[k]]->clone();
          float want[7];
          want[0] = t->get_1d();
          Vec2f a = t->get_2d();
          want[1] = a.x;
          want[2] = a.y;
          want[3] = t->get_1d();
          Vec2f b = t->get_2d();
          want[4] = b.x;
          want[5] = b.y;
          want[6] = t->get_1d();
          for (size_t c = 0; c < 7; ++c)
            ASSERT_EQ(out[c * stride + k], want[c])
                << "spp " << spp << " n " << n << " mixed " << mixed << " k " << k << " c " << c;
        }
        // Nothing past each coordinate's row of `which.size()` values is written.
        for (size_t c = 0; c < 7; ++c)
          for (size_t k = which.size(); k < stride; ++k) ASSERT_EQ(out[c * stride + k], -1.f);
      }
    }
  }
}

TEST(HaltonSampler, EachDimensionIsStratifiedInItsBase) {
  // Dimension d uses base prime(d): base^m samples hit each of base^m intervals once.
  for (auto [spp, dim] : {std::pair{8, 0}, {9, 1}, {25, 2}, {49, 3}}) {
    HaltonSampler s({spp, 2});
    std::vector<int> count(static_cast<size_t>(spp), 0);
    for (int i = 0; i < spp; ++i) {
      s.start_pixel_sample({7, 1}, i);
      Vec2f p = dim < 2 ? s.get_pixel_2d() : s.get_2d();
      float v = dim % 2 == 0 ? p.x : p.y;
      ++count[static_cast<size_t>(v * static_cast<float>(spp))];
    }
    EXPECT_EQ(std::count(count.begin(), count.end(), 1), spp) << "dimension " << dim;
  }
}

}  // namespace
}  // namespace nrlab
