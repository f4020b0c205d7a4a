#include "core/experiment/sweep_spec.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/strings.h"
#include "core/experiment/job_kind.h"
#include "core/sampling/pcg32.h"

namespace nrlab {

namespace fs = std::filesystem;

namespace {

/// A string as a double-quoted YAML scalar (a file path with any characters in an override).
std::string yaml_quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// `key` of `map` must be one of `names` (a map whose single key says what it is).
std::string one_of(const Config& map, const std::string& key, const std::vector<std::string>& names) {
  if (std::find(names.begin(), names.end(), key) == names.end())
    map.fail(key, format("unknown kind '{}'{}; expected one of {}", key, did_you_mean(key, names),
                         join(names, ", ")));
  return key;
}

/// The YAML text of a scalar or a list of scalars (what an override can carry).
std::string value_text(const Config& node) {
  if (node.is_map())
    node.fail("an axis value must be a scalar or a list, not a map (vary its keys one by one)");
  return detail::node_text(*node.raw());
}

/// `set:` maps: dotted keys (`film.resolution: [64, 64]`) and nested maps (`film: {resolution:
/// ...}`, what a command-line override `set.film.resolution=...` makes) both become "a.b=value",
/// in order, so a later assignment of the same key wins.
void read_assignments(const Config& map, const std::string& prefix, std::vector<Assignment>& out) {
  for (const std::string& key : map.keys()) {
    Config node = map.node(key);
    if (node.is_map())
      read_assignments(node, prefix + key + ".", out);
    else
      out.push_back({prefix + key, value_text(node)});
  }
}

std::vector<Assignment> read_assignments(const Config& map) {
  std::vector<Assignment> out;
  read_assignments(map, "", out);
  return out;
}

/// grid: the cartesian product of the listed values, the first key varying slowest.
std::vector<std::vector<Assignment>> read_grid(const Config& grid) {
  std::vector<std::vector<Assignment>> points{{}};
  if (grid.keys().empty()) grid.fail("a grid axis needs at least one key");
  for (const std::string& key : grid.keys()) {
    Config values = grid.node(key);
    if (!values.is_sequence()) grid.fail(key, "must be a list of values");
    std::vector<Config> items = values.items();
    if (items.empty()) grid.fail(key, "an axis needs at least one value (the list is empty)");
    std::vector<std::vector<Assignment>> next;
    for (const auto& p : points)
      for (const Config& v : items) {
        auto q = p;
        q.push_back({key, value_text(v)});
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }
  return points;
}

/// zip: the i-th values of every key together; all lists must have one length.
std::vector<std::vector<Assignment>> read_zip(const Config& zip) {
  if (zip.keys().empty()) zip.fail("a zip axis needs at least one key");
  std::vector<std::vector<Assignment>> points;
  std::string first_key;
  for (const std::string& key : zip.keys()) {
    Config values = zip.node(key);
    if (!values.is_sequence()) zip.fail(key, "must be a list of values");
    std::vector<Config> items = values.items();
    if (items.empty()) zip.fail(key, "an axis needs at least one value (the list is empty)");
    if (first_key.empty()) {
      first_key = key;
      points.resize(items.size());
    } else if (items.size() != points.size()) {
      zip.fail(key, format("zipped axes need equal lengths: '{}' has {} values, '{}' has {}", key,
                           items.size(), first_key, points.size()));
    }
    for (size_t i = 0; i < items.size(); ++i) points[i].push_back({key, value_text(items[i])});
  }
  return points;
}

/// random: `samples` points, each key drawn from its distribution with one seeded generator.
std::vector<std::vector<Assignment>> read_random(const Config& random) {
  const int samples = random.require<int>("samples");
  if (samples < 1 || samples > 100000) random.fail("samples", "must be in [1, 100000]");
  const auto seed = random.get<uint64_t>("seed", 0);
  Config keys = random.child("keys");
  if (keys.keys().empty()) random.fail("keys", "a random axis needs at least one key");
  struct Dist {
    std::string key, kind;
    double lo = 0, hi = 0;
    std::vector<std::string> choices;
  };
  std::vector<Dist> dists;
  for (const std::string& key : keys.keys()) {
    Config d = keys.child(key);
    std::vector<std::string> kinds = d.keys();
    if (kinds.size() != 1)
      keys.fail(key, "give exactly one distribution: uniform, log_uniform, int or choice");
    Dist dist{key, one_of(d, kinds[0], {"uniform", "log_uniform", "int", "choice"})};
    if (dist.kind == "choice") {
      Config list = d.node("choice");
      if (!list.is_sequence() || list.items().empty())
        d.fail("choice", "must be a non-empty list of values");
      for (const Config& v : list.items()) dist.choices.push_back(value_text(v));
    } else {
      auto range = d.get<std::vector<double>>(dist.kind, {});
      if (range.size() != 2 || !(range[0] <= range[1]) || !std::isfinite(range[0]) ||
          !std::isfinite(range[1]))
        d.fail(dist.kind, "must be a range [low, high] with low <= high");
      if (dist.kind == "log_uniform" && !(range[0] > 0))
        d.fail(dist.kind, "a log-uniform range must be positive");
      if (dist.kind == "int" && (range[0] != std::floor(range[0]) || range[1] != std::floor(range[1])))
        d.fail(dist.kind, "an int range needs integer bounds");
      dist.lo = range[0];
      dist.hi = range[1];
    }
    dists.push_back(std::move(dist));
  }
  Pcg32 rng(seed, 0x5eed);
  std::vector<std::vector<Assignment>> points(static_cast<size_t>(samples));
  for (auto& p : points)
    for (const Dist& d : dists) {
      std::string v;
      if (d.kind == "uniform") {
        v = detail::float_text(d.lo + (d.hi - d.lo) * rng.next_double());
      } else if (d.kind == "log_uniform") {
        v = detail::float_text(
            std::exp(std::log(d.lo) + (std::log(d.hi) - std::log(d.lo)) * rng.next_double()));
      } else if (d.kind == "int") {
        const auto span = static_cast<uint32_t>(d.hi - d.lo + 1);
        v = std::to_string(static_cast<int64_t>(d.lo) + rng.uniform_u32(span));
      } else {
        v = d.choices[rng.uniform_u32(static_cast<uint32_t>(d.choices.size()))];
      }
      p.push_back({d.key, v});
    }
  return points;
}

/// A readable, file-system-safe piece of a run's folder name.
std::string name_part(const Assignment& a) {
  std::string key = a.key.substr(a.key.rfind('.') == std::string::npos ? 0 : a.key.rfind('.') + 1);
  std::string text = key + "=" + a.value, out;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '=' || c == '-' ||
        c == '+' || c == '_')
      out += c;
    else if (!out.empty() && out.back() != '-' && c != ' ' && c != '"')
      out += '-';
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.substr(0, 40);
}

}  // namespace

SweepSpec load_sweep_spec(const fs::path& file, const std::vector<std::string>& overrides) {
  Config cfg = Config::load(file, "sweep");
  cfg.apply_overrides(overrides);
  SweepSpec s;
  s.file = fs::absolute(file).lexically_normal();
  s.name = cfg.get<std::string>("name", file.stem().string());
  if (s.name.empty() || s.name.find('/') != std::string::npos)
    cfg.fail("name", "must be a non-empty name without '/'");
  // The job kind runs every point and supplies the defaults below; an unknown one lists the
  // registered kinds.
  s.command = cfg.require<std::string>("command");
  const JobKind job = job_kind(s.command, cfg.where("command"), cfg.path_of("command"));
  s.base = fs::absolute(cfg.require_path("base")).lexically_normal();
  if (!fs::is_regular_file(s.base))
    cfg.fail("base", format("the base config '{}' does not exist", s.base.string()));
  s.set = read_assignments(cfg.child("set"));

  if (cfg.has("reference")) {
    Config r = cfg.child("reference");
    SweepReference ref;
    ref.set = read_assignments(r.child("set"));
    ref.key = r.get<std::string>("key", ref.key);
    ref.output = r.get<std::string>("output", ref.output);
    if (ref.output.empty() || ref.output.find("..") != std::string::npos)
      r.fail("output", "must name a file inside the reference run's folder");
    s.reference = ref;
  }

  for (const Config& axis : cfg.sequence("axes")) {
    std::vector<std::string> kinds = axis.keys();
    if (kinds.size() != 1) axis.fail("each axis is one of grid: {...}, zip: {...}, random: {...}");
    const std::string kind = one_of(axis, kinds[0], {"grid", "zip", "random"});
    if (kind == "grid") s.axes.push_back(read_grid(axis.child("grid")));
    if (kind == "zip") s.axes.push_back(read_zip(axis.child("zip")));
    if (kind == "random") s.axes.push_back(read_random(axis.child("random")));
    for (const Assignment& a : s.axes.back().front()) {
      if (std::find(s.axis_keys.begin(), s.axis_keys.end(), a.key) != s.axis_keys.end())
        axis.fail(format("the key '{}' is varied by two axes", a.key));
      s.axis_keys.push_back(a.key);
    }
  }

  s.repeats = cfg.get<int>("repeats", 1);
  if (s.repeats < 1 || s.repeats > 1000) cfg.fail("repeats", "must be in [1, 1000]");
  s.seed_key = cfg.get<std::string>("seed_key", job.seed_key);
  s.seed_start = cfg.get<int64_t>("seed_start", 0);
  if (s.repeats > 1 &&
      std::find(s.axis_keys.begin(), s.axis_keys.end(), s.seed_key) != s.axis_keys.end())
    cfg.fail("seed_key", format("'{}' is also an axis; repeats set it", s.seed_key));

  Config res = cfg.child("resources");
  s.resources.threads = res.get<int>("threads", 0);
  if (s.resources.threads < 0 || s.resources.threads > 1024)
    res.fail("threads", "must be in [0, 1024] (0 = chosen from the cores and --jobs)");
  s.resources.memory = res.get<std::string>("memory", s.resources.memory);
  s.resources.time_minutes = res.get<int>("time_minutes", s.resources.time_minutes);
  if (s.resources.time_minutes < 1) res.fail("time_minutes", "must be >= 1");
  Config slurm = cfg.child("slurm");
  s.resources.partition = slurm.get<std::string>("partition", "");
  s.resources.max_parallel = slurm.get<int>("max_parallel", 0);
  if (s.resources.max_parallel < 0) slurm.fail("max_parallel", "must be >= 0 (0 = no limit)");
  s.resources.retries = slurm.get<int>("retries", 1);
  if (s.resources.retries < 0 || s.resources.retries > 10) slurm.fail("retries", "must be in [0, 10]");
  s.resources.sbatch_args = slurm.get<std::vector<std::string>>("sbatch_args", {});

  Config report = cfg.child("report");
  s.report.metric = report.get<std::string>("metric", job.metric);
  s.report.higher_is_better =
      report.get_choice("better", job.higher_is_better ? "higher" : "lower",
                        {"lower", "higher"}) == "higher";
  cfg.check_unused();
  s.yaml = cfg.to_yaml();
  return s;
}

SweepPlan plan_sweep(const SweepSpec& spec, const fs::path& sweep_dir) {
  SweepPlan plan;
  if (spec.reference) {
    SweepRun r;
    r.index = -1;
    r.name = "reference";
    r.is_reference = true;
    r.overrides = spec.set;
    for (const Assignment& a : spec.reference->set) r.overrides.push_back(a);
    plan.reference = r;
  }
  // The product of the axis groups, the first group varying slowest.
  std::vector<std::vector<Assignment>> points{{}};
  for (const auto& group : spec.axes) {
    std::vector<std::vector<Assignment>> next;
    for (const auto& p : points)
      for (const auto& g : group) {
        auto q = p;
        q.insert(q.end(), g.begin(), g.end());
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }
  const size_t total = points.size() * static_cast<size_t>(spec.repeats);
  const int digits = total > 1000 ? static_cast<int>(std::to_string(total - 1).size()) : 3;
  for (const auto& point : points)
    for (int rep = 0; rep < spec.repeats; ++rep) {
      SweepRun r;
      r.index = static_cast<int>(plan.runs.size());
      r.values = point;
      r.repeat = rep;
      std::string index = std::to_string(r.index);
      r.name = std::string(static_cast<size_t>(std::max(0, digits - static_cast<int>(index.size()))), '0') + index;
      for (const Assignment& a : point) r.name += "_" + name_part(a);
      r.overrides = spec.set;
      if (spec.reference)
        r.overrides.push_back(
            {spec.reference->key,
             yaml_quoted((fs::absolute(sweep_dir) / "runs" / "reference" / spec.reference->output)
                                     .lexically_normal()
                                     .string())});
      r.overrides.insert(r.overrides.end(), point.begin(), point.end());
      if (spec.repeats > 1) {
        r.seed = spec.seed_start + rep;
        r.overrides.push_back({spec.seed_key, std::to_string(*r.seed)});
        r.name += "_seed=" + std::to_string(*r.seed);
      }
      plan.runs.push_back(std::move(r));
    }
  return plan;
}

namespace {

Json assignments_json(const std::vector<Assignment>& v) {
  Json a = Json::array();
  for (const Assignment& x : v) a.push_back(x.text());
  return a;
}

Json run_json(const SweepRun& r) {
  Json j = Json::object();
  j.set("index", r.index);
  j.set("name", r.name);
  Json values = Json::object();
  for (const Assignment& a : r.values) values.set(a.key, a.value);
  j.set("values", values);
  j.set("repeat", r.repeat);
  if (r.seed) j.set("seed", *r.seed);
  j.set("overrides", assignments_json(r.overrides));
  return j;
}

}  // namespace

Json plan_to_json(const SweepSpec& spec, const SweepPlan& plan) {
  Json j = Json::object();
  j.set("name", spec.name);
  j.set("command", spec.command);
  j.set("spec", spec.file.string());
  j.set("base", spec.base.string());
  Json keys = Json::array();
  for (const auto& k : spec.axis_keys) keys.push_back(k);
  j.set("axis_keys", keys);
  j.set("repeats", spec.repeats);
  j.set("seed_key", spec.seed_key);
  Json report = Json::object();
  report.set("metric", spec.report.metric);
  report.set("better", spec.report.higher_is_better ? "higher" : "lower");
  j.set("report", report);
  if (plan.reference) {
    Json ref = run_json(*plan.reference);
    ref.set("key", spec.reference->key);
    ref.set("output", spec.reference->output);
    j.set("reference", ref);
  }
  Json runs = Json::array();
  for (const SweepRun& r : plan.runs) runs.push_back(run_json(r));
  j.set("runs", runs);
  return j;
}

}  // namespace nrlab
