// Tests for core/base: formatting, checks, errors, strings, registry, stats, files, parallel loops.
#include <atomic>
#include <fstream>
#include <numeric>

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/huge_pages.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/progress.h"
#include "core/base/registry.h"
#include "core/base/stats.h"
#include "core/base/strings.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(Format, Placeholders) {
  EXPECT_EQ(format("{} + {} = {}", 1, 2, 3), "1 + 2 = 3");
  EXPECT_EQ(format("{:.2f}", 3.14159), "3.14");
  EXPECT_EQ(format("{:>5}|{:<4}|", 42, "ab"), "   42|ab  |");
  EXPECT_EQ(format("{:03d}", 7), "007");
  EXPECT_EQ(format("{{literal}} {}", true), "{literal} true");
  EXPECT_EQ(format("{:.1%}", 0.25), "25.0%");
  // Mismatched argument counts never throw.
  EXPECT_EQ(format("{} {}", 1), "1 {?}");
  EXPECT_EQ(format("{}", 1, 2), "1 [+1 args]");
}

TEST(Check, PrintsBothOperands) {
  int n = 70, capacity = 64;
  NR_EXPECT_THROW_MSG(NR_CHECK(n, <=, capacity), InternalError,
                      "n <= capacity (n = 70, capacity = 64)");
  EXPECT_NO_THROW(NR_CHECK(capacity, <, n));
  NR_EXPECT_THROW_MSG(NR_CHECK_MSG(n == 3, "n was {}", n), InternalError, "n was 70");
}

TEST(Errors, CarryLocationAndExitCodes) {
  ConfigError ce({"a.yaml", 3, 5}, "film.width", "expected an integer");
  EXPECT_STREQ(ce.what(), "a.yaml:3:5: key 'film.width': expected an integer");
  EXPECT_EQ(ce.where().line, 3);
  InputError ie("mesh.obj", "NaN vertex");
  EXPECT_STREQ(ie.what(), "mesh.obj: NaN vertex");
  EXPECT_EQ(exit_code_for(ce), 2);
  EXPECT_EQ(exit_code_for(ie), 2);
  EXPECT_EQ(exit_code_for(InternalError("x")), 1);
  EXPECT_EQ(exit_code_for(std::runtime_error("x")), 1);
}

TEST(Strings, EditDistanceAndSuggestions) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("spp", "psp"), 1u);  // transposition
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(closest_match("sammples", {"samples", "seed", "type"}), "samples");
  EXPECT_EQ(closest_match("x", {"spp", "seed"}), "");
  EXPECT_EQ(did_you_mean("raduis", {"radius", "center"}), " (did you mean 'radius'?)");
  EXPECT_EQ(join({"a", "b", "c"}, ", "), "a, b, c");
  EXPECT_EQ(split("a.b..c", '.'), (std::vector<std::string>{"a", "b", "", "c"}));
  EXPECT_EQ(trim("  x y \n"), "x y");
}

struct Shape {
  virtual ~Shape() = default;
  virtual int sides() const = 0;
};
struct Tri : Shape {
  int sides() const override { return 3; }
};
struct Quad : Shape {
  int sides() const override { return 4; }
};

TEST(Registry, CreatesByNameAndListsKnownOnError) {
  Registry<std::unique_ptr<Shape>()> reg("shape");
  reg.add("triangle", "three sides", [] { return std::make_unique<Tri>(); });
  reg.add("quad", "four sides", [] { return std::make_unique<Quad>(); });
  EXPECT_EQ(reg.create("quad")->sides(), 4);
  EXPECT_EQ(reg.names(), (std::vector<std::string>{"quad", "triangle"}));
  NR_EXPECT_THROW_MSG(
      reg.get("triangel", {"s.yaml", 2, 7}, "type"), ConfigError,
      "s.yaml:2:7: key 'type': unknown shape 'triangel' (did you mean 'triangle'?); "
      "known: quad, triangle");
  EXPECT_THROW(reg.add("quad", "again", [] { return std::make_unique<Quad>(); }), InternalError);
}

TEST(Stats, CountersAndTimers) {
  Counter& c = counter("test.events");
  c.reset();
  c.add(3);
  counter("test.events").add(2);
  EXPECT_EQ(c.value(), 5);
  { ScopedTimer t("test.phase"); }
  EXPECT_EQ(timer("test.phase").count(), 1);
  bool found = false;
  for (auto& [name, v] : counter_values())
    if (name == "test.events") found = v == 5;
  EXPECT_TRUE(found);
}

TEST(Files, AtomicWriteLeavesNoTemporaryFiles) {
  testing::ScratchDir dir;
  auto path = dir / "sub/out.txt";
  write_file_atomic(path, "hello");
  EXPECT_EQ(read_file(path), "hello");
  {
    // An AtomicFile that is never committed leaves neither the final nor the temporary file.
    AtomicFile f(dir / "never.txt");
    std::ofstream(f.temp_path()) << "partial";
    EXPECT_TRUE(fs::exists(f.temp_path()));
    EXPECT_EQ(f.temp_path().extension(), ".txt");
  }
  EXPECT_FALSE(fs::exists(dir / "never.txt"));
  int n_files = 0;
  for (auto& e : fs::recursive_directory_iterator(dir.path())) n_files += e.is_regular_file();
  EXPECT_EQ(n_files, 1);
  NR_EXPECT_THROW_MSG(read_file(dir / "missing.txt"), InputError, "missing.txt: file not found");
}

TEST(Parallel, CoversEveryIndexOnceWithAnyThreadCount) {
  for (int threads : {1, 2, 3}) {
    set_num_threads(threads);
    std::vector<std::atomic<int>> hits(10007);
    std::atomic<int> max_thread{0};
    parallel_for(static_cast<int64_t>(hits.size()), 64, [&](int64_t b, int64_t e, int t) {
      for (int64_t i = b; i < e; ++i) hits[static_cast<size_t>(i)]++;
      int m = max_thread.load();
      while (t > m && !max_thread.compare_exchange_weak(m, t)) {
      }
    });
    for (auto& h : hits) ASSERT_EQ(h.load(), 1);
    EXPECT_LT(max_thread.load(), threads);
  }
  set_num_threads(0);
}

TEST(Parallel, PropagatesExceptionsAndRunsNestedLoopsSerially) {
  set_num_threads(2);
  EXPECT_THROW(parallel_for(1000, 10,
                            [](int64_t b, int64_t, int) {
                              if (b == 500) throw InputError("x", "boom");
                            }),
               InputError);
  std::atomic<int64_t> sum{0};
  parallel_for(10, 1, [&](int64_t, int64_t, int) {
    parallel_for(10, 1, [&](int64_t b, int64_t e, int) { sum += e - b; });
  });
  EXPECT_EQ(sum.load(), 100);
  set_num_threads(0);
}

TEST(Parallel, ThreadCountHooksSeeEveryChange) {
  int seen = -1;
  add_thread_count_hook("test", [&](int n) { seen = n; });
  EXPECT_EQ(seen, num_threads());
  set_num_threads(1);
  EXPECT_EQ(seen, 1);
  set_num_threads(0);
  EXPECT_EQ(seen, hardware_threads());
}

TEST(Progress, LineModePrintsEveryTenPercent) {
  std::vector<std::string> lines;
  set_log_sink([&](LogLevel, std::string_view m) { lines.emplace_back(m); });
  {
    ProgressBar bar("render", 100, "px", ProgressBar::Mode::Lines);
    for (int i = 0; i < 100; ++i) bar.update(1);
  }
  set_log_sink({});
  // 10%, 20%, ..., 90% while running, and the final line.
  ASSERT_EQ(lines.size(), 10u);
  EXPECT_NE(lines[0].find("render  10%"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("ETA"), std::string::npos) << lines[0];
  EXPECT_NE(lines[9].find("100%"), std::string::npos) << lines[9];
  EXPECT_EQ(human_number(1234567), "1.23 M");
  EXPECT_EQ(human_number(12), "12");
  EXPECT_EQ(human_duration(125), "2 min 05 s");
}

TEST(Log, CountsWarningsEvenWhenSilenced) {
  reset_log_stats();
  set_log_sink([](LogLevel, std::string_view) {});
  set_log_level(LogLevel::Error);
  log_warn("first {}", 1);
  log_warn("second");
  set_log_level(LogLevel::Info);
  set_log_sink({});
  EXPECT_EQ(warning_count(), 2u);
  EXPECT_EQ(first_warnings().front(), "first 1");
  EXPECT_EQ(parse_log_level("debug"), LogLevel::Debug);
  EXPECT_THROW(parse_log_level("loud"), ConfigError);
}

}  // namespace
}  // namespace nrlab

namespace nrlab {
namespace {

TEST(HugePages, AFreedBlockIsHandedOutAgainForTheSameSize) {
  const size_t big = (size_t(3) << 20) + 123;
  void* a = huge_page_alloc(big);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(a) % (size_t(2) << 20), 0u);
  static_cast<char*>(a)[big - 1] = 1;
  huge_page_free(a);
  void* b = huge_page_alloc(big - 100);  // the same 2 MiB-rounded size
  EXPECT_EQ(a, b);
  void* c = huge_page_alloc(big);  // the cached block is taken: a new one
  EXPECT_NE(b, c);
  huge_page_free(b);
  huge_page_free(c);
  // Small blocks are plain aligned allocations, freed at once.
  void* s = huge_page_alloc(100);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(s) % 64, 0u);
  huge_page_free(s);
  huge_page_free(nullptr);
  // More freed blocks than the cache keeps: the oldest go back to the system (no leak to
  // observe here; the calls must simply stay valid).
  std::vector<void*> blocks;
  for (int i = 0; i < 8; ++i) blocks.push_back(huge_page_alloc((size_t(2) << 20) * (i + 1)));
  for (void* p : blocks) huge_page_free(p);
}

}  // namespace
}  // namespace nrlab
