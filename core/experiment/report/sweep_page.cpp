// The sweep page of `nrlab report`.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "core/base/format.h"
#include "core/base/strings.h"
#include "core/experiment/job_kind.h"
#include "core/experiment/report/figures.h"
#include "core/experiment/report/files.h"
#include "core/experiment/report/images.h"
#include "core/experiment/report/page.h"
#include "core/experiment/report/pages.h"
#include "core/experiment/report/stats.h"
#include "core/experiment/results.h"

namespace nrlab::report {

namespace fs = std::filesystem;

namespace {

struct Point {
  std::string key;                  ///< the axis values as text
  std::vector<std::string> values;  ///< per axis key
  std::vector<const Json*> rows;    ///< its runs (repeats)
};

}  // namespace

std::string sweep_page(const fs::path& dir, const fs::path& tmp, const ReportOptions& options,
                       std::vector<std::string>& warnings) {
  const Json plan = Json::parse_file((dir / "plan.json").string());
  const std::string command = plan.at("command").as_string();
  const JobKind kind = job_kind(command);
  std::vector<std::string> axes;
  for (const Json& k : plan.at("axis_keys").as_array()) axes.push_back(k.as_string());
  const std::string metric_name = plan.at("report").at("metric").as_string();
  const std::string metric = "metric." + metric_name;
  const bool higher = plan.at("report").at("better").as_string() == "higher";
  std::vector<Json> rows = write_results(dir);

  // Points: the runs with equal axis values (repeats differ only in the seed).
  std::vector<Point> points;
  std::map<std::string, size_t> point_of;
  for (const Json& r : rows) {
    Point p;
    for (const std::string& a : axes) {
      const Json* v = r.find(a);
      p.values.push_back(v ? (v->is_string() ? v->as_string() : v->dump()) : "");
    }
    p.key = join(p.values, " ");
    auto [it, added] = point_of.emplace(p.key, points.size());
    if (added) points.push_back(p);
    points[it->second].rows.push_back(&r);
  }
  // A point's values as "key=value, ..." with short keys; `skip_first` leaves out the first
  // axis (when the series of a figure already say it).
  auto point_label = [&](const Point& p, bool skip_first = false) {
    std::vector<std::string> parts;
    for (size_t i = skip_first && axes.size() > 1 ? 1 : 0; i < axes.size(); ++i) {
      std::string k =
          axes[i].substr(axes[i].rfind('.') == std::string::npos ? 0 : axes[i].rfind('.') + 1);
      parts.push_back(k + "=" + p.values[i]);
    }
    return parts.empty() ? std::string("base") : join(parts, ", ");
  };
  auto stat_at = [&](const Point& p, const std::string& key) {
    std::vector<double> v;
    for (const Json* r : p.rows)
      if (r->at("status").as_string() == "ok")
        if (auto x = number_at(*r, key)) v.push_back(*x);
    return stat_of(v);
  };

  std::map<std::string, int> status_counts;
  for (const Json& r : rows) ++status_counts[r.at("status").as_string()];
  std::vector<std::string> counts;
  for (const auto& [st, n] : status_counts) counts.push_back(format("{} {}", n, st));

  std::string body = format("<h1>Sweep: {}</h1>\n", esc(plan.at("name").as_string()));
  body += format(
      "<p>{} runs ({}) of <code>nrlab {}</code> on <code>{}</code>; axes: {}; repeats: {}; "
      "accuracy metric: {} ({} is better). Folder <code>{}</code>; results in "
      "<a href=\"../results.csv\">results.csv</a>.</p>\n",
      rows.size(), join(counts, ", "), esc(command), esc(plan.at("base").as_string()),
      esc(axes.empty() ? "none" : join(axes, ", ")), plan.at("repeats").dump(),
      esc(label_of(metric_name)), higher ? "higher" : "lower",
      esc(fs::absolute(dir).lexically_normal().string()));
  body += protocol_html();

  // Series: one per value of the first axis when there are several axes.
  auto series_key = [&](const Point& p) {
    return axes.size() > 1 ? axes[0].substr(axes[0].rfind('.') + 1) + "=" + p.values[0]
                           : std::string("points");
  };
  std::vector<std::string> series_names;
  for (const Point& p : points)
    if (std::find(series_names.begin(), series_names.end(), series_key(p)) == series_names.end())
      series_names.push_back(series_key(p));

  Json figures = Json::object();
  figures.set("figures", Json::array());
  auto pareto_figure = [&](const std::string& name, const std::string& xkey,
                           const std::string& title) {
    Json f = figure(name, "pareto", title, with_unit(xkey), with_unit(metric));
    Json dirs = Json::object();
    dirs.set("x", "min");
    dirs.set("y", higher ? "max" : "min");
    f.set("pareto", dirs);
    std::vector<double> all_x, all_y;
    for (const std::string& sn : series_names) {
      std::vector<double> x, y, xe, ye;
      Json labels = Json::array();
      for (const Point& p : points) {
        if (series_key(p) != sn) continue;
        Stat sx = stat_at(p, xkey), sy = stat_at(p, metric);
        if (sx.n == 0 || sy.n == 0) continue;
        x.push_back(sx.mean);
        y.push_back(sy.mean);
        xe.push_back(sx.sd);
        ye.push_back(sy.sd);
        labels.push_back(point_label(p, true));
      }
      if (x.empty()) continue;
      all_x.insert(all_x.end(), x.begin(), x.end());
      all_y.insert(all_y.end(), y.begin(), y.end());
      Json s = series(sn, x, y);
      if (plan.at("repeats").as_int() > 1) {
        Json jx = Json::array(), jy = Json::array();
        for (double v : xe) jx.push_back(v);
        for (double v : ye) jy.push_back(v);
        s.set("xerr", jx);
        s.set("yerr", jy);
      }
      if (points.size() <= 30) s.set("labels", labels);
      f.at("series").push_back(s);
    }
    f.set("xscale", scale_for(all_x));
    f.set("yscale", scale_for(all_y));
    figures.at("figures").push_back(f);
  };
  pareto_figure("pareto_time", "time_seconds",
                label_of(metric_name) + " against " + kind.time_label);
  // The job kind's further costs, each with its own front ("model size": pareto_model_size).
  for (const std::string& cost : kind.pareto_columns) {
    std::string stem = label_of(cost);
    std::replace(stem.begin(), stem.end(), ' ', '_');
    pareto_figure("pareto_" + stem, cost, label_of(metric_name) + " against " + label_of(cost));
  }
  // The metric against each numeric axis, one line per combination of the other axes' values.
  for (size_t a = 0; a < axes.size(); ++a) {
    std::vector<std::pair<std::string, std::vector<const Point*>>> lines;  // in plan order
    bool numeric = true;
    for (const Point& p : points) {
      numeric = numeric && parse_number(p.values[a]).has_value();
      std::vector<std::string> others;
      for (size_t b = 0; b < axes.size(); ++b)
        if (b != a) others.push_back(axes[b].substr(axes[b].rfind('.') + 1) + "=" + p.values[b]);
      const std::string label = others.empty() ? label_of(metric_name) : join(others, ", ");
      auto it =
          std::find_if(lines.begin(), lines.end(), [&](const auto& l) { return l.first == label; });
      if (it == lines.end()) it = lines.insert(lines.end(), {label, {}});
      it->second.push_back(&p);
    }
    if (!numeric) continue;
    const std::string short_key = axes[a].substr(axes[a].rfind('.') + 1);
    Json f = figure("metric_vs_" + short_key, "lines",
                    label_of(metric_name) + " against " + axes[a], axes[a], with_unit(metric));
    std::vector<double> all_x, all_y;
    for (const auto& [label, ps] : lines) {
      std::vector<std::pair<double, Stat>> xy;
      for (const Point* p : ps) {
        Stat s = stat_at(*p, metric);
        if (s.n > 0) xy.emplace_back(*parse_number(p->values[a]), s);
      }
      std::sort(xy.begin(), xy.end(),
                [](const auto& l, const auto& r) { return l.first < r.first; });
      if (xy.empty()) continue;
      std::vector<double> x, y;
      Json ye = Json::array();
      for (const auto& [xv, s] : xy) {
        x.push_back(xv);
        y.push_back(s.mean);
        ye.push_back(s.sd);
      }
      all_x.insert(all_x.end(), x.begin(), x.end());
      all_y.insert(all_y.end(), y.begin(), y.end());
      Json sj = series(label, x, y);
      sj.set("marker", true);
      if (plan.at("repeats").as_int() > 1) sj.set("yerr", ye);
      f.at("series").push_back(sj);
    }
    f.set("xscale", scale_for(all_x));
    f.set("yscale", scale_for(all_y));
    figures.at("figures").push_back(f);
  }
  // Every run's metric against time, from its metrics.jsonl.
  {
    const std::string& time_label = kind.time_label;
    Json f =
        figure("curves", "lines", label_of(metric_name) + " against " + time_label + ", every run",
               time_label + " [s]", with_unit(metric));
    std::vector<double> all_x;
    std::vector<double> all_y;
    for (const Json& r : rows) {
      std::vector<double> x, y;
      for (const Json& l : read_jsonl(dir / "runs" / r.at("run").as_string() / "metrics.jsonl"))
        if (const Json* k = l.find("kind"); k && k->is_string() && k->as_string() == "eval")
          if (auto sx = number_at(l, "seconds"), sy = number_at(l, metric_name); sx && sy) {
            x.push_back(*sx);
            y.push_back(*sy);
          }
      if (x.empty()) continue;
      all_x.insert(all_x.end(), x.begin(), x.end());
      all_y.insert(all_y.end(), y.begin(), y.end());
      Json s = series(r.at("run").as_string(), x, y);
      s.set("marker", true);
      f.at("series").push_back(s);
    }
    if (!f.at("series").as_array().empty()) {
      f.set("xscale", scale_for(all_x));
      f.set("yscale", scale_for(all_y));
      const size_t n = f.at("series").as_array().size();
      if (n > 16)
        f.set("legend", false);  // too many to name; the tables list every run
      else if (n > 6)
        f.set("legend", "outside");
      f.set("width", 9.0);
      figures.at("figures").push_back(f);
    }
  }
  const bool drawn = draw_figures(figures, tmp / "figures", options, warnings);
  body += "<h2>Accuracy against cost</h2>\n<div class=figs>\n";
  for (const Json& f : figures.at("figures").as_array()) body += figure_html(f, drawn);
  body += "</div>\n";

  // The Pareto front over time (means), to mark in the table.
  std::set<size_t> front;
  {
    std::vector<std::tuple<double, double, size_t>> pts;
    for (size_t i = 0; i < points.size(); ++i) {
      Stat t = stat_at(points[i], "time_seconds"), m = stat_at(points[i], metric);
      if (t.n && m.n) pts.emplace_back(t.mean, higher ? m.mean : -m.mean, i);
    }
    std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
      return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) < std::get<0>(b)
                                              : std::get<1>(a) > std::get<1>(b);
    });
    double best = -INFINITY;
    for (const auto& [t, m, i] : pts)
      if (m > best) {
        best = m;
        front.insert(i);
      }
  }

  // Table of points sorted by the metric, best first.
  std::vector<size_t> order(points.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    Stat sa = stat_at(points[a], metric), sb = stat_at(points[b], metric);
    if (!sa.n || !sb.n) return sa.n > sb.n;
    return higher ? sa.mean > sb.mean : sa.mean < sb.mean;
  });
  std::vector<std::string> metric_cols;
  for (const std::string& c : result_columns(rows, axes, kind))
    if (c.rfind("metric.", 0) == 0) metric_cols.push_back(c);
  std::vector<std::string> cost_cols = {"time_seconds", "wall_seconds", "peak_memory_mib"};
  cost_cols.insert(cost_cols.end(), kind.cost_columns.begin(), kind.cost_columns.end());
  body += format(
      "<h2>Points sorted by {}</h2>\n<p class=n>Mean &plusmn; sample standard deviation "
      "over the repeats that finished; highlighted rows are on the Pareto front of {} "
      "against time.</p>\n<table><tr><th>#</th>",
      esc(label_of(metric_name)), esc(label_of(metric_name)));
  for (const std::string& a : axes) body += format("<th class=l>{}</th>", esc(a));
  for (const std::string& c : metric_cols) body += format("<th>{}</th>", esc(with_unit(c)));
  for (const std::string& c : cost_cols) body += format("<th>{}</th>", esc(with_unit(c)));
  body += "<th>runs ok</th></tr>\n";
  for (size_t rank = 0; rank < order.size(); ++rank) {
    const Point& p = points[order[rank]];
    int ok = 0;
    for (const Json* r : p.rows) ok += r->at("status").as_string() == "ok";
    body += format("<tr{}><td>{}</td>", front.count(order[rank]) ? " class=front" : "", rank + 1);
    for (const std::string& v : p.values) body += format("<td class=l>{}</td>", esc(v));
    for (const std::string& c : metric_cols) body += "<td>" + stat_text(stat_at(p, c)) + "</td>";
    for (const std::string& c : cost_cols) body += "<td>" + stat_text(stat_at(p, c)) + "</td>";
    body += format("<td>{}/{}</td></tr>\n", ok, p.rows.size());
  }
  body += "</table>\n";

  // Images of every point (its first finished run).
  std::string images;
  int shown = 0;
  for (size_t rank = 0; rank < order.size() && shown < 24; ++rank) {
    const Point& p = points[order[rank]];
    for (const Json* r : p.rows) {
      if (r->at("status").as_string() != "ok") continue;
      const fs::path run = dir / "runs" / r->at("run").as_string();
      const auto summary = read_json(run / "summary.json");
      if (!summary) continue;
      if (auto imgs = run_images(run, *summary)) {
        images +=
            image_panel(imgs->first, imgs->second, tmp / "images", format("p{:03}", shown),
                        format("#{} {} ({})", rank + 1, point_label(p), r->at("run").as_string()));
        ++shown;
      }
      break;
    }
  }
  if (!images.empty())
    body +=
        "<h2>Reference | result | error map</h2>\n<p class=n>Points in the order of the table; "
        "crops show the two regions of largest error, enlarged.</p>\n" +
        images;

  // Every run.
  body += "<h2>All runs</h2>\n<table><tr><th class=l>run</th><th class=l>status</th>";
  const std::vector<std::string> cols = result_columns(rows, axes, kind);
  for (size_t i = 2; i < cols.size(); ++i) body += format("<th>{}</th>", esc(with_unit(cols[i])));
  body += "</tr>\n";
  for (const Json& r : rows) {
    const std::string name = r.at("run").as_string(), st = r.at("status").as_string();
    body += format("<tr><td class=l><a href=\"../runs/{}/\">{}</a></td><td class=\"l {}\">{}</td>",
                   esc(name), esc(name), esc(st), esc(st));
    for (size_t i = 2; i < cols.size(); ++i) {
      const Json* v = r.find(cols[i]);
      std::string text = !v               ? ""
                         : v->is_number() ? num(v->as_number())
                         : v->is_string() ? v->as_string()
                                          : v->dump();
      if (text.size() > 160) text = text.substr(0, 160) + "...";
      body += format("<td{}>{}</td>", v && v->is_number() ? "" : " class=l", esc(text));
    }
    body += "</tr>\n";
  }
  body += "</table>\n";
  body += "<h2>Spec</h2>\n<pre>" + esc(read_text(dir / "spec.yaml")) + "</pre>\n";
  for (const Json& r : rows)
    if (r.at("status").as_string() == "ok")
      if (auto s = read_json(dir / "runs" / r.at("run").as_string() / "summary.json")) {
        body += "<h2>Provenance (first finished run)</h2>\n" + provenance_html(*s);
        break;
      }
  return body;
}

}  // namespace nrlab::report
