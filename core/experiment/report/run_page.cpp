// The run page of `nrlab report`.
#include <algorithm>
#include <cmath>
#include <map>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/experiment/job_kind.h"
#include "core/experiment/report/figures.h"
#include "core/experiment/report/files.h"
#include "core/experiment/report/images.h"
#include "core/experiment/report/page.h"
#include "core/experiment/report/pages.h"
#include "core/experiment/report/stats.h"

namespace nrlab::report {

namespace fs = std::filesystem;

namespace {

/// The job kind of a run's summary.json "command". A folder of a command that is no job kind
/// (`nrlab eval`'s) is described by its name alone: its time is plain "time", no facts under
/// the title, no evaluations table.
JobKind kind_of(const std::string& command) {
  if (job_kinds().contains(command)) return job_kind(command);
  JobKind kind;
  kind.name = command;
  kind.time_label = "time";
  return kind;
}

/// Keys of metrics.jsonl lines that are bookkeeping, not a metric to plot.
bool is_bookkeeping(const std::string& k) {
  return k == "step" || k == "seconds" || k == "wall_seconds" || k == "eval_seconds" ||
         k == "spp" || k == "relmse_eps" || k == "views" || k == "skipped_steps" || k == "lr";
}

/// Figures of one run's metrics.jsonl: training loss, throughput (the train lines'
/// NAME_per_second rates) and every evaluation metric against time.
void run_curve_figures(const std::vector<Json>& lines, const std::string& time_label,
                       Json& figures) {
  const std::string prefix;
  std::vector<double> t, loss;
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> evals, rates;
  for (const Json& l : lines) {
    const Json* kind = l.find("kind");
    if (!kind || !kind->is_string()) continue;
    auto secs = number_at(l, "seconds");
    if (!secs) continue;
    if (kind->as_string() == "train") {
      if (auto v = number_at(l, "loss")) {
        t.push_back(*secs);
        loss.push_back(*v);
      }
      for (const auto& [k, v] : l.as_object())
        if (v.is_number() && k.size() > 11 && k.compare(k.size() - 11, 11, "_per_second") == 0 &&
            std::isfinite(v.as_number()) && v.as_number() > 0) {
          rates[k].first.push_back(*secs);
          rates[k].second.push_back(v.as_number());
        }
    } else if (kind->as_string() == "eval") {
      for (const auto& [k, v] : l.as_object())
        if (v.is_number() && !is_bookkeeping(k) && std::isfinite(v.as_number())) {
          evals[k].first.push_back(*secs);
          evals[k].second.push_back(v.as_number());
        }
    }
  }
  if (!rates.empty()) {
    Json f = figure(prefix + "throughput_vs_time", "lines",
                    "training throughput against " + time_label, time_label + " [s]", "per second");
    f.set("yscale", "log");
    for (const auto& [k, xy] : rates) f.at("series").push_back(series(k, xy.first, xy.second));
    figures.at("figures").push_back(f);
  }
  if (!loss.empty()) {
    Json f = figure(prefix + "loss_vs_time", "lines", "training loss against " + time_label,
                    time_label + " [s]", "loss");
    f.set("yscale", scale_for(loss));
    f.at("series").push_back(series("loss", t, loss));
    figures.at("figures").push_back(f);
  }
  for (const auto& [k, xy] : evals) {
    Json f = figure(prefix + k + "_vs_time", "lines", label_of(k) + " against " + time_label,
                    time_label + " [s]", with_unit(k));
    f.set("yscale", scale_for(xy.second));
    Json s = series(label_of(k), xy.first, xy.second);
    s.set("marker", true);
    f.at("series").push_back(s);
    figures.at("figures").push_back(f);
  }
}

std::string metrics_table(const Json& summary) {
  const Json* m = summary.find("metrics");
  if (!m || !m->is_object()) return "";
  std::string h = "<table><tr><th class=l>metric</th><th>value</th></tr>";
  for (const auto& [k, v] : m->as_object())
    if (v.is_number())
      h += format("<tr><td class=l>{}</td><td>{}</td></tr>", esc(with_unit(k)), num(v.as_number()));
  return h + "</table>\n";
}

/// The evaluations of a run (its metrics.jsonl eval lines) as a table: accuracy against the
/// job kind's time, with what each evaluation cost.
std::string evaluations_table(const std::vector<Json>& lines, const std::string& time_label) {
  std::vector<const Json*> evals;
  std::vector<std::string> keys;
  for (const Json& l : lines) {
    const Json* kind = l.find("kind");
    if (!kind || !kind->is_string() || kind->as_string() != "eval") continue;
    evals.push_back(&l);
    for (const auto& [k, v] : l.as_object())
      if (v.is_number() && k != "step" && k != "seconds" && k != "wall_seconds" &&
          std::find(keys.begin(), keys.end(), k) == keys.end())
        keys.push_back(k);
  }
  if (evals.empty()) return "";
  std::string h = format("<table><tr><th>step</th><th>{} [s]</th>", esc(time_label));
  for (const std::string& k : keys) h += format("<th>{}</th>", esc(with_unit(k)));
  h += "</tr>";
  for (const Json* l : evals) {
    auto cell = [&](const std::string& k) {
      auto v = number_at(*l, k);
      return v ? num(*v) : std::string("-");
    };
    auto step = number_at(*l, "step");
    h += format("<tr><td>{}</td><td>{}</td>",
                step ? format("{}", static_cast<int64_t>(*step)) : "-", cell("seconds"));
    for (const std::string& k : keys) h += format("<td>{}</td>", cell(k));
    h += "</tr>";
  }
  return h + "</table>\n";
}

/// summary.json's "throughput" (rays, samples and their rates over the whole training).
std::string throughput_table(const Json& summary) {
  const Json* t = summary.find("throughput");
  if (!t || !t->is_object()) return "";
  std::string h = "<table><tr><th class=l>quantity</th><th>value</th></tr>";
  for (const auto& [k, v] : t->as_object())
    if (v.is_number())
      h += format("<tr><td class=l>{}</td><td>{}</td></tr>", esc(k), num(v.as_number()));
  return h + "</table>\n";
}

}  // namespace

std::string run_page(const fs::path& run, const fs::path& tmp, const ReportOptions& options,
                     std::vector<std::string>& warnings) {
  const auto summary = read_json(run / "summary.json");
  if (!summary) throw InputError((run / "summary.json").string(), "unreadable summary.json");
  const Json& s = *summary;
  const std::string command = s.at("command").as_string();
  const JobKind kind = kind_of(command);
  std::string body = format("<h1>{} run: {}</h1>\n", esc(command), esc(run.filename().string()));
  body += format("<p>status <b class={}>{}</b>, wall time {} s, folder <code>{}</code></p>\n",
                 esc(s.at("status").as_string()), esc(s.at("status").as_string()),
                 num(s.at("wall_seconds").as_number()),
                 esc(fs::absolute(run).lexically_normal().string()));
  if (const Json* e = s.find("error")) body += format("<p class=warn>{}</p>", esc(e->as_string()));
  for (const std::string& path : kind.run_facts)
    if (const Json* v = find_summary_value(s, path); v && v->is_string())
      body += format("<p><b>{}</b>: {}</p>\n", esc(path.substr(path.rfind('.') + 1)),
                     esc(v->as_string()));
  body += "<h2>Metrics</h2>\n" + metrics_table(s) + protocol_html();
  const std::vector<Json> lines = read_jsonl(run / "metrics.jsonl");
  if (!kind.evaluations_heading.empty())
    if (const std::string evals = evaluations_table(lines, kind.time_label); !evals.empty())
      body += "<h2>" + esc(kind.evaluations_heading) + "</h2>\n" + evals;
  if (const std::string tp = throughput_table(s); !tp.empty())
    body +=
        "<h2>Training throughput</h2>\n<p>Totals over the training time and overall rates.</p>\n" +
        tp;

  Json figures = Json::object();
  figures.set("figures", Json::array());
  run_curve_figures(lines, kind.time_label, figures);
  const bool drawn = draw_figures(figures, tmp / "figures", options, warnings);
  if (!figures.at("figures").as_array().empty()) {
    body += "<h2>Metrics against time</h2>\n<div class=figs>\n";
    for (const Json& f : figures.at("figures").as_array()) body += figure_html(f, drawn);
    body += "</div>\n";
  }
  if (auto imgs = run_images(run, s)) {
    body += "<h2>Images</h2>\n";
    body +=
        image_panel(imgs->first, imgs->second, tmp / "images", "run", "reference | result | error");
  } else if (fs::exists(run / "image.png")) {
    fs::create_directories(tmp / "images");
    fs::copy_file(run / "image.png", tmp / "images" / "image.png",
                  fs::copy_options::overwrite_existing);
    body += "<h2>Image</h2><figure><img src=\"images/image.png\" alt=\"image\"></figure>\n";
  }
  body += "<h2>Config</h2>\n<pre>" + esc(read_text(run / "config.yaml")) + "</pre>\n";
  body += "<h2>Provenance</h2>\n" + provenance_html(s);
  return body;
}

}  // namespace nrlab::report
