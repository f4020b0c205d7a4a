// Config strictness, typed access, parent inheritance, command-line overrides, resolved output.
#include <cmath>

#include "core/config/config.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

Config parse(const std::string& yaml) {
  return Config::parse(yaml, "test.yaml", "test");
}

TEST(Config, TypedAccessWithDefaults) {
  Config c = parse("spp: 64\nscale: 2.5\nname: cornell\nrobust: true\nsize: [256, 128]\n");
  EXPECT_EQ(c.get<int>("spp", 1), 64);
  EXPECT_DOUBLE_EQ(c.get<double>("scale", 1.0), 2.5);
  EXPECT_EQ(c.get<std::string>("name", "x"), "cornell");
  EXPECT_TRUE(c.get<bool>("robust", false));
  EXPECT_EQ((c.get<std::array<int, 2>>("size", {1, 1})), (std::array<int, 2>{256, 128}));
  EXPECT_EQ(c.get<int>("seed", 7), 7);
  EXPECT_FLOAT_EQ(c.get<float>("exposure", 0.5f), 0.5f);
  EXPECT_NO_THROW(c.check_unused());
  // Defaults are recorded, so the resolved config is complete.
  std::string yaml = c.to_yaml();
  EXPECT_NE(yaml.find("seed: 7  # default"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("exposure: 0.5  # default"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("size: [256, 128]"), std::string::npos) << yaml;
}

TEST(Config, WrongTypesNameFileLineAndKey) {
  Config c =
      parse("film:\n  width: abc\n  height: 1.5\n  gain: \"2\"\n  flag: yes\n  big: 99999999999\n");
  Config film = c.child("film");
  NR_EXPECT_THROW_MSG(film.get<int>("width", 1), ConfigError,
                      "test.yaml:2:10: key 'film.width': expected an integer, found 'abc'");
  NR_EXPECT_THROW_MSG(film.get<int>("height", 1), ConfigError, "expected an integer, found '1.5'");
  NR_EXPECT_THROW_MSG(film.get<float>("gain", 1), ConfigError,
                      "expected a number, found the string \"2\"");
  NR_EXPECT_THROW_MSG(film.get<bool>("flag", false), ConfigError, "expected true or false");
  NR_EXPECT_THROW_MSG(film.get<int>("big", 1), ConfigError, "out of range");
  NR_EXPECT_THROW_MSG(parse("x: .nan").get<float>("x", 0), ConfigError, "NaN is not a valid value");
  EXPECT_TRUE(std::isinf(parse("x: inf").get<float>("x", 0)));
  NR_EXPECT_THROW_MSG(film.require<int>("depth"), ConfigError,
                      "key 'film.depth': required key is missing");
  NR_EXPECT_THROW_MSG((parse("v: [1, 2]").get<std::array<float, 3>>("v", {})), ConfigError,
                      "expected a list of 3 numbers");
}

TEST(Config, UnusedKeysAreErrorsWithSuggestions) {
  Config c = parse("sampler:\n  spp: 4\n  sede: 3\nintegrator: ao\n");
  Config s = c.child("sampler");
  s.get<int>("spp", 1);
  s.get<int>("seed", 0);
  c.get<std::string>("integrator", "");
  NR_EXPECT_THROW_MSG(
      c.check_unused(), ConfigError,
      "test.yaml:3:3: key 'sampler.sede': unknown key, or not used by this component "
      "(did you mean 'seed'?)");
  // A whole unread sub-tree is reported at its key.
  Config d = parse("used: 1\nextra:\n  a: 1\n");
  d.get<int>("used", 0);
  NR_EXPECT_THROW_MSG(d.check_unused(), ConfigError, "test.yaml:2:1: key 'extra'");
  EXPECT_EQ(d.unused_keys().size(), 1u);
  // Elements of lists are checked too.
  Config e = parse("objects:\n  - type: sphere\n    raduis: 2\n");
  for (const Config& o : e.sequence("objects")) {
    o.get<std::string>("type", "");
    o.get<float>("radius", 1);
  }
  NR_EXPECT_THROW_MSG(e.check_unused(), ConfigError, "key 'objects.0.raduis'");
}

TEST(Config, MalformedYamlAndDuplicates) {
  NR_EXPECT_THROW_MSG(parse("a: [1, 2\nb: 3\n"), ConfigError, "test.yaml:");
  NR_EXPECT_THROW_MSG(parse("a: [1, 2\nb: 3\n"), ConfigError, "malformed YAML");
  NR_EXPECT_THROW_MSG(parse("a: 1\nb: 2\na: 3\n"), ConfigError,
                      "test.yaml:3:1: key 'a': duplicate key (first defined at line 1)");
  NR_EXPECT_THROW_MSG(parse("- 1\n- 2\n"), ConfigError, "expected a map of keys at the top level");
  EXPECT_NO_THROW(parse(""));
  NR_EXPECT_THROW_MSG(Config::load("/nonexistent/x.yaml", "t"), ConfigError,
                      "config file not found");
}

TEST(Config, ChoicesSuggest) {
  Config c = parse("filter: gausian\n");
  NR_EXPECT_THROW_MSG(
      c.get_choice("filter", "box", {"box", "gaussian", "tent"}), ConfigError,
      "unknown value 'gausian' (did you mean 'gaussian'?); expected one of: box, gaussian, tent");
}

TEST(Config, ParentInheritanceWithRelativePaths) {
  testing::ScratchDir dir;
  dir.write("base/base.yaml",
            "film:\n  width: 64\n  height: 64\nsampler:\n  spp: 4\nmesh: bunny.obj\n");
  dir.write("exp/child.yaml", "parent: ../base/base.yaml\nfilm:\n  width: 128\nname: child\n");
  Config c = Config::load(dir / "exp/child.yaml", "test");
  Config film = c.child("film");
  EXPECT_EQ(film.get<int>("width", 0), 128);  // overridden by the child
  EXPECT_EQ(film.get<int>("height", 0), 64);  // inherited
  EXPECT_EQ(c.child("sampler").get<int>("spp", 0), 4);
  EXPECT_EQ(c.get<std::string>("name", ""), "child");
  // A relative path resolves against the file it was written in (the parent here).
  EXPECT_EQ(c.require_path("mesh"), (dir.path() / "base/bunny.obj").lexically_normal());
  // Locations point at the file that holds the value.
  EXPECT_EQ(c.where("name").file, (dir / "exp/child.yaml").string());
  EXPECT_EQ(film.where("height").file, (dir / "exp/../base/base.yaml").lexically_normal().string());
  EXPECT_EQ(c.to_yaml().find("parent"), std::string::npos);
}

TEST(Config, ParentErrors) {
  testing::ScratchDir dir;
  dir.write("a.yaml", "parent: b.yaml\n");
  dir.write("b.yaml", "parent: a.yaml\n");
  NR_EXPECT_THROW_MSG(Config::load(dir / "a.yaml", "t"), ConfigError, "'parent' chain loops back");
  dir.write("c.yaml", "x: 1\nparent: missing.yaml\n");
  NR_EXPECT_THROW_MSG(Config::load(dir / "c.yaml", "t"), ConfigError,
                      "c.yaml:2:9: key 'parent': parent config");
}

TEST(Config, CommandLineOverrides) {
  Config c = parse("sampler:\n  spp: 4\nobjects:\n  - radius: 1\n  - radius: 2\n");
  c.apply_overrides(
      {"sampler.spp=64", "film.size=[32, 16]", "objects.1.radius=5", "scene=builtin:cornell_box"});
  EXPECT_EQ(c.child("sampler").get<int>("spp", 0), 64);
  EXPECT_EQ((c.child("film").get<std::array<int, 2>>("size", {})), (std::array<int, 2>{32, 16}));
  auto objects = c.sequence("objects");
  EXPECT_FLOAT_EQ(objects[0].get<float>("radius", 0), 1.f);
  EXPECT_FLOAT_EQ(objects[1].get<float>("radius", 0), 5.f);
  EXPECT_EQ(c.get<std::string>("scene", ""), "builtin:cornell_box");
  EXPECT_NO_THROW(c.check_unused());

  // Type errors in overrides name the override.
  Config d = parse("sampler:\n  spp: 4\n");
  d.apply_override("sampler.spp=many");
  NR_EXPECT_THROW_MSG(
      d.child("sampler").get<int>("spp", 1), ConfigError,
      "command-line override 'sampler.spp=many': key 'sampler.spp': expected an integer");
  // A misspelled override is an unused key with a suggestion.
  Config e = parse("sampler:\n  spp: 4\n");
  e.apply_override("sampler.sppp=8");
  e.child("sampler").get<int>("spp", 1);
  NR_EXPECT_THROW_MSG(e.check_unused(), ConfigError, "did you mean 'spp'?");
  // Structural errors.
  NR_EXPECT_THROW_MSG(e.apply_override("sampler.spp.x=1"), ConfigError,
                      "'sampler.spp' is a scalar, not a map");
  NR_EXPECT_THROW_MSG(parse("o: [1]").apply_override("o.3=1"), ConfigError,
                      "'3' is not a valid index");
  NR_EXPECT_THROW_MSG(e.apply_override("novalue"), ConfigError, "expected key=value");
  NR_EXPECT_THROW_MSG(e.apply_override("parent=x.yaml"), ConfigError, "cannot be overridden");
}

TEST(Config, ResolvedConfigReloadsToTheSameValues) {
  Config c = parse("a:\n  b: 2\nname: \"007\"\n");
  c.child("a").get<int>("b", 0);
  c.child("a").get<double>("c", 0.25);
  c.get<std::string>("name", "");
  c.get<std::vector<float>>("list", {1.f, 2.5f});
  Config back = Config::parse(c.to_yaml(), "resolved.yaml", "test");
  EXPECT_EQ(back.child("a").get<int>("b", 0), 2);
  EXPECT_DOUBLE_EQ(back.child("a").get<double>("c", 0), 0.25);
  EXPECT_EQ(back.get<std::string>("name", ""), "007");
  EXPECT_EQ(back.get<std::vector<float>>("list", {}), (std::vector<float>{1.f, 2.5f}));
  EXPECT_NO_THROW(back.check_unused());
}

TEST(Config, KeyLogRecordsSchemaPaths) {
  Config c = Config::parse("objects:\n  - radius: 1\n", "x.yaml", "keylogtest");
  for (const Config& o : c.sequence("objects")) o.get<float>("radius", 1);
  c.child("film").get<int>("width", 32);
  auto log = config_keys_read();
  ASSERT_TRUE(log.count("keylogtest:objects[].radius"));
  EXPECT_EQ(log["keylogtest:objects[].radius"].type, "float");
  ASSERT_TRUE(log.count("keylogtest:film.width"));
  EXPECT_EQ(log["keylogtest:film.width"].default_value, "32");
}

}  // namespace
}  // namespace nrlab
