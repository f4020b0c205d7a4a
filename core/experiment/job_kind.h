// Job kinds: what sweeps and reports need to know about a kind of run (render, train, dataset,
// and the ones to come), described by the library that owns the job rather than guessed from
// its command name. Sweeps read the config schema, the default seed key, the run's validation
// and the overrides every sweep run gets; results.csv reads the time key and the summary
// fields; reports read the time's label, a run's facts and evaluations table, and the cost
// columns and Pareto figures.
//
// Each library registers the kinds of its own jobs from its register function (core: render,
// datasets: dataset, neural: train), so a new kind of job arrives as one registration next to
// its job, with no edit in core/experiment/.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/json.h"
#include "core/base/registry.h"
#include "core/config/config.h"

namespace nrlab {

/// One column of results.csv taken from a run's summary.json.
struct SummaryField {
  std::string column;  ///< the column's name ("spp", "parameter_mib")
  std::string path;    ///< the dotted path of the value in summary.json ("render.spp")
  double scale = 1;    ///< multiplies the value (bytes to MiB: 1 / 2^20); 1 keeps it as written
};

/// A kind of run that sweeps can execute and reports can read.
struct JobKind {
  /// The nrlab command that runs it: each sweep run is `nrlab NAME BASE key=value ...`.
  std::string name;
  /// The schema its configs are loaded with (Config::load), e.g. "render", "train".
  std::string schema;
  /// The dotted summary.json path of the time accuracy is plotted against (results'
  /// time_seconds), e.g. "render.render_seconds", "train_seconds".
  std::string time_key;
  /// That time in words, for figure titles and axis labels ("render time", "training time").
  std::string time_label;
  /// The report's default accuracy metric (a key of summary.json's "metrics").
  std::string metric;
  /// Whether a higher `metric` is better (the default of a sweep spec's report.better).
  bool higher_is_better = false;
  /// The config key a sweep's repeats set by default (a sweep spec's seed_key).
  std::string seed_key;
  /// Further results.csv columns from summary.json, in column order.
  std::vector<SummaryField> summary_fields;
  /// key=value overrides every sweep run gets on top of the sweep's, so that its log holds no
  /// progress bar (e.g. "train.progress=false").
  std::vector<std::string> sweep_overrides;
  /// Dotted summary.json paths of text values a run report names under its title, labelled by
  /// their last part (e.g. "method", "render.integrator").
  std::vector<std::string> run_facts;
  /// The heading of a run report's table of the run's metrics.jsonl evaluations ("eval" lines:
  /// accuracy against time with what each evaluation cost); empty: no such table.
  std::string evaluations_heading;
  /// Result columns that the sweep report's point table shows as cost besides time, wall time
  /// and peak memory (e.g. "parameter_mib").
  std::vector<std::string> cost_columns;
  /// Result columns that get a Pareto figure of accuracy against them in sweep reports, besides
  /// time (e.g. "parameter_mib", "peak_memory_mib").
  std::vector<std::string> pareto_columns;
  /// Validates a config of this kind (loaded with `schema`, overrides applied) as the job would
  /// read it: ConfigError / InputError for bad input; builds, renders, writes nothing and
  /// changes no global state.
  std::function<void(const Config&)> check;
};

/// The family of job kinds: each factory returns its kind's description.
using JobKindRegistry = Registry<JobKind()>;

/// The shared registry of job kinds (family "job kind"); empty until a library's register
/// function fills it.
JobKindRegistry& job_kinds();

/// The description of the registered kind `name`; ConfigError at `where` (about `key`) listing
/// the known kinds when there is none.
JobKind job_kind(std::string_view name, const SourceLocation& where = {},
                 const std::string& key = {});

/// The value at the dotted `path` of `summary` ("render.spp"), or nullptr when absent.
const Json* find_summary_value(const Json& summary, std::string_view path);

/// The value of `field` in `summary` as a results.csv cell: the value itself when the scale is
/// 1, else the number scaled; null when absent or not a number.
Json summary_field_value(const Json& summary, const SummaryField& field);

}  // namespace nrlab
