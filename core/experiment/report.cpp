#include "core/experiment/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/config/config.h"
#include "core/experiment/results.h"
#include "core/image/error_map.h"
#include "core/image/image.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"
#include "core/run/run_dir.h"

#ifndef NRLAB_SOURCE_DIR
#define NRLAB_SOURCE_DIR ""
#endif

namespace nrlab {

namespace fs = std::filesystem;

namespace {

// --- Small helpers -----------------------------------------------------------------------------

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::optional<Json> read_json(const fs::path& p) {
  if (!fs::exists(p)) return std::nullopt;
  try {
    return Json::parse_file(p.string());
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::vector<Json> read_jsonl(const fs::path& p) {
  std::vector<Json> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      out.push_back(Json::parse(line, p.string()));
    } catch (const std::exception&) {
      // A line cut short by an interrupted run: skip it.
    }
  }
  return out;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The unit of a metric or column, for table headers and axis labels.
std::string unit_of(const std::string& name) {
  std::string n = name.rfind("metric.", 0) == 0 ? name.substr(7) : name;
  if (n.find("psnr") != std::string::npos) return "dB";
  if (n.find("seconds") != std::string::npos) return "s";
  if (n.find("mib") != std::string::npos) return "MiB";
  if (n == "rmse" || n == "mse") return "linear radiance";
  return "";
}

std::string label_of(const std::string& name) {
  std::string n = name.rfind("metric.", 0) == 0 ? name.substr(7) : name;
  static const std::map<std::string, std::string> names = {
      {"psnr", "PSNR"},         {"psnr_srgb", "PSNR (sRGB)"}, {"ssim", "SSIM"},
      {"ssim_srgb", "SSIM (sRGB)"}, {"rmse", "RMSE"},        {"mse", "MSE"},
      {"relmse", "relMSE"},     {"time_seconds", "time"},    {"wall_seconds", "wall time"},
      {"peak_memory_mib", "peak memory"}, {"parameter_mib", "model size"},
      {"loss", "training loss"}};
  auto it = names.find(n);
  return it == names.end() ? n : it->second;
}

std::string with_unit(const std::string& name) {
  const std::string u = unit_of(name);
  return label_of(name) + (u.empty() ? "" : " [" + u + "]");
}

/// Numbers for tables: 4 significant digits, scientific for very small or large values.
std::string num(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "NaN" : (v > 0 ? "inf" : "-inf");
  const double a = std::fabs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) return format("{:.3e}", v);
  if (a >= 100) return format("{:.1f}", v);
  return format("{:.4g}", v);
}

struct Stat {
  double mean = 0, sd = 0;
  int n = 0;
};

Stat stat_of(const std::vector<double>& v) {
  Stat s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(v.size() - 1));  // sample standard deviation
  }
  return s;
}

std::string stat_text(const Stat& s) {
  if (s.n == 0) return "&ndash;";
  if (s.n == 1) return num(s.mean);
  return format("{} &plusmn; {} <span class=n>(n={})</span>", num(s.mean), num(s.sd), s.n);
}

std::optional<double> number_at(const Json& row, const std::string& key) {
  const Json* v = row.find(key);
  if (!v || !v->is_number() || !std::isfinite(v->as_number())) return std::nullopt;
  return v->as_number();
}

std::optional<double> parse_number(const std::string& s) {
  double v = 0;
  bool is_nan = false;
  if (detail::parse_float_text(s, v, is_nan) && !is_nan && std::isfinite(v)) return v;
  return std::nullopt;
}

// --- Figures -------------------------------------------------------------------------------

Json series(const std::string& label, const std::vector<double>& x, const std::vector<double>& y) {
  Json s = Json::object();
  s.set("label", label);
  Json jx = Json::array(), jy = Json::array();
  for (double v : x) jx.push_back(v);
  for (double v : y) jy.push_back(v);
  s.set("x", jx);
  s.set("y", jy);
  return s;
}

Json figure(const std::string& name, const std::string& kind, const std::string& title,
            const std::string& xlabel, const std::string& ylabel) {
  Json f = Json::object();
  f.set("name", name);
  f.set("kind", kind);
  f.set("title", title);
  f.set("xlabel", xlabel);
  f.set("ylabel", ylabel);
  f.set("series", Json::array());
  return f;
}

/// Log scale when every value is positive and they span more than a factor of 20.
std::string scale_for(const std::vector<double>& v) {
  if (v.empty()) return "linear";
  double lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
  return lo > 0 && hi / lo > 20 ? "log" : "linear";
}

/// Runs figures.py on `spec`; false (with a warning) if it could not draw them.
bool draw_figures(const Json& spec, const fs::path& dir, std::vector<std::string>& warnings) {
  if (spec.at("figures").as_array().empty()) return true;
  fs::create_directories(dir);
  const fs::path spec_file = dir / "figures.json";
  write_file_atomic(spec_file, spec.dump(1) + "\n");
  const fs::path python = report_python(), script = report_figures_script();
  if (!fs::exists(script)) {
    warnings.push_back(format("figures skipped: {} not found (set NRLAB_FIGURES_SCRIPT)",
                              script.string()));
    return false;
  }
  const fs::path log = dir / "figures.log";
  auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  const std::string cmd = format("{} {} {} {} > {} 2>&1", quote(python.string()),
                                 quote(script.string()), quote(spec_file.string()),
                                 quote(dir.string()), quote(log.string()));
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0) {
    std::string tail = read_text(log);
    if (tail.size() > 600) tail = tail.substr(tail.size() - 600);
    warnings.push_back(format("figures failed ({} exited with {}): {}", script.filename().string(),
                              code, tail));
    return false;
  }
  return true;
}

std::string figure_html(const Json& f, bool drawn) {
  const std::string name = f.at("name").as_string();
  if (!drawn) return format("<p class=warn>figure '{}' could not be drawn</p>", esc(name));
  return format(
      "<figure><img src=\"figures/{}.png\" alt=\"{}\">"
      "<figcaption>{} &middot; <a href=\"figures/{}.pdf\">PDF</a> &middot; "
      "<a href=\"figures/{}.svg\">SVG</a></figcaption></figure>\n",
      esc(name), esc(f.at("title").as_string()), esc(f.at("title").as_string()), esc(name),
      esc(name));
}

// --- Images --------------------------------------------------------------------------------

Image crop(const Image& img, int x0, int y0, int w, int h, int scale) {
  Image out(w * scale, h * scale, img.channels());
  for (int y = 0; y < h * scale; ++y)
    for (int x = 0; x < w * scale; ++x)
      for (int c = 0; c < img.channels(); ++c)
        out.at(x, y, c) = img.at(std::min(img.width() - 1, x0 + x / scale),
                                 std::min(img.height() - 1, y0 + y / scale), c);
  return out;
}

/// The `count` windows of size w x h with the largest summed error, not overlapping.
std::vector<std::pair<int, int>> worst_windows(const Image& err, int w, int h, int count) {
  const int W = err.width(), H = err.height();
  // Summed-area table of the error (non-finite errors count as large).
  std::vector<double> sat(static_cast<size_t>(W + 1) * static_cast<size_t>(H + 1), 0.0);
  auto at = [&](int x, int y) -> double& {
    return sat[static_cast<size_t>(y) * static_cast<size_t>(W + 1) + static_cast<size_t>(x)];
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float e = err.at(x, y, 0);
      at(x + 1, y + 1) = (std::isfinite(e) ? e : 1e3) + at(x, y + 1) + at(x + 1, y) - at(x, y);
    }
  std::vector<std::pair<int, int>> picked;
  const int step = std::max(1, std::min(w, h) / 4);
  for (int k = 0; k < count; ++k) {
    double best = -1;
    std::pair<int, int> where{-1, -1};
    for (int y = 0; y + h <= H; y += step)
      for (int x = 0; x + w <= W; x += step) {
        bool overlaps = false;
        for (auto [px, py] : picked)
          overlaps = overlaps || (std::abs(px - x) < w && std::abs(py - y) < h);
        if (overlaps) continue;
        double s = at(x + w, y + h) - at(x, y + h) - at(x + w, y) + at(x, y);
        if (s > best) {
          best = s;
          where = {x, y};
        }
      }
    if (where.first < 0) break;
    picked.push_back(where);
  }
  return picked;
}

/// Writes reference | result | error map (and crops of the two worst regions) as PNGs named
/// STEM_*.png in `dir`; returns the HTML of the panel.
std::string image_panel(const Image& reference_in, const Image& result_in, const fs::path& dir,
                        const std::string& stem, const std::string& caption) {
  Image reference = reference_in.with_channels(3), result = result_in.with_channels(3);
  if (reference.width() != result.width() || reference.height() != result.height())
    return format("<p class=warn>{}: the result is {}x{}, the reference {}x{}</p>", esc(caption),
                  result.width(), result.height(), reference.width(), reference.height());
  fs::create_directories(dir);
  ErrorMapOptions eo;
  eo.kind = ErrorKind::Absolute;
  ErrorMap em = error_map(result, reference, eo);
  Image err = pixel_errors(result, reference, eo);
  write_image(dir / (stem + "_reference.png"), reference);
  write_image(dir / (stem + "_result.png"), result);
  write_image(dir / (stem + "_error.png"), em.image);
  const ImageMetrics m = compute_metrics(result, reference);
  std::string html = format(
      "<div class=panel><div class=caption>{}</div><div class=row>"
      "<figure><img src=\"images/{}_reference.png\" alt=\"reference\"><figcaption>reference"
      "</figcaption></figure>"
      "<figure><img src=\"images/{}_result.png\" alt=\"result\"><figcaption>result: PSNR(sRGB) "
      "{:.2f} dB, SSIM(sRGB) {:.4f}, RMSE {}</figcaption></figure>"
      "<figure><img src=\"images/{}_error.png\" alt=\"error map\"><figcaption>error map: {}"
      "</figcaption></figure></div>\n",
      esc(caption), stem, stem, m.psnr_srgb, m.ssim_srgb, num(m.rmse), stem, esc(em.to_string()));
  const int cw = std::max(8, std::min(reference.width(), reference.height()) / 6);
  const int scale = std::max(1, 192 / cw);
  int k = 0;
  for (auto [x, y] : worst_windows(err, cw, cw, 2)) {
    html += "<div class=row>";
    for (const auto& [img, what] : {std::pair<const Image*, const char*>{&reference, "reference"},
                                    {&result, "result"}, {&em.image, "error"}}) {
      const std::string file = format("{}_crop{}_{}.png", stem, k, what);
      write_image(dir / file, crop(*img, x, y, cw, cw, scale));
      html += format(
          "<figure class=crop><img src=\"images/{}\" alt=\"crop\"><figcaption>{} at ({}, {}), "
          "{}x{} px, x{}</figcaption></figure>",
          file, what, x, y, cw, cw, scale);
    }
    html += "</div>\n";
    ++k;
  }
  return html + "</div>\n";
}

/// The reference and result of a run folder, if it has image outputs: a render with
/// metrics.reference, or a training run with reference.png and reconstruction.png.
std::optional<std::pair<Image, Image>> run_images(const fs::path& run, const Json& summary) {
  try {
    if (fs::exists(run / "reference.png") && fs::exists(run / "reconstruction.png"))
      return std::pair{read_image(run / "reference.png"), read_image(run / "reconstruction.png")};
    if (const Json* m = summary.find("metrics"))
      if (const Json* ref = m->find("reference"); ref && fs::exists(run / "image.exr"))
        if (fs::exists(ref->as_string()))
          return std::pair{read_image(ref->as_string()), read_image(run / "image.exr")};
  } catch (const std::exception& e) {
    log_warn("report: cannot read the images of {}: {}", run.string(), e.what());
  }
  return std::nullopt;
}

// --- Page ----------------------------------------------------------------------------------

const char* kStyle = R"(
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:2em auto;max-width:1300px;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;font-size:.9em;margin:.5em 0}th,td{border:1px solid #ddd;padding:.25em .5em;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}tr.front td{background:#fff7d6}
pre{background:#f6f6f6;padding:.8em;overflow:auto;font-size:.85em;max-height:30em}
figure{display:inline-block;margin:.4em;vertical-align:top}figure img{max-width:100%}
.figs figure img{width:620px}.row{display:flex;flex-wrap:wrap}.row figure{flex:0 0 auto}.row figure img{width:300px;image-rendering:pixelated}
.crop img{width:192px!important}figcaption{font-size:.8em;color:#555;max-width:320px}
.panel{border:1px solid #e5e5e5;margin:.8em 0;padding:.4em}.caption{font-weight:600;margin:.2em .4em}
.warn{color:#a00}.n{color:#777;font-size:.85em}.ok{color:#070}.failed,.timeout{color:#a00}
)";

/// Marks the page as checked once every image has loaded (a browser test reads the marker) and
/// reports broken images on the console.
const char* kImageCheck = R"(<script>
window.addEventListener('load', function () {
  var broken = [];
  document.querySelectorAll('img').forEach(function (img) {
    if (!img.complete || img.naturalWidth === 0) broken.push(img.getAttribute('src'));
  });
  broken.forEach(function (src) { console.error('image did not load: ' + src); });
  document.body.setAttribute('data-images', broken.length ? 'broken:' + broken.length : 'ok');
  document.body.setAttribute('data-image-count', String(document.images.length));
});
</script>)";

std::string page(const std::string& title, const std::string& body) {
  return format(
      "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>{}</title>"
      "<meta name=viewport content=\"width=device-width, initial-scale=1\"><style>{}</style>"
      "</head>\n<body data-images=pending>\n{}\n{}\n</body></html>\n",
      esc(title), kStyle, body, kImageCheck);
}

std::string provenance_html(const Json& summary) {
  const Json* p = summary.find("provenance");
  if (!p) return "";
  std::string h = "<table>";
  for (const auto& [k, v] : p->as_object())
    h += format("<tr><th class=l>{}</th><td class=l>{}</td></tr>", esc(k),
                esc(v.is_string() ? v.as_string() : v.dump()));
  if (const Json* t = summary.find("threads"))
    h += format("<tr><th class=l>threads</th><td class=l>{}</td></tr>", t->dump());
  if (const Json* f = summary.find("finished_at"))
    h += format("<tr><th class=l>finished</th><td class=l>{}</td></tr>", esc(f->as_string()));
  return h + "</table>\n";
}

const char* kProtocol =
    "<p class=n>Metrics: PSNR and SSIM on the linear images clamped to [0, 1] and sRGB-encoded "
    "(SSIM: Wang et al. 2004, 11x11 Gaussian window, &sigma; = 1.5, valid windows); MSE, RMSE "
    "and relMSE (&epsilon; = 0.01) on linear radiance. Times are the run's own render or "
    "training time; wall time includes set-up and evaluation. Memory is the run's peak resident "
    "memory.</p>\n";

// --- Run report ----------------------------------------------------------------------------

/// Keys of metrics.jsonl lines that are bookkeeping, not a metric to plot.
bool is_bookkeeping(const std::string& k) {
  return k == "step" || k == "seconds" || k == "wall_seconds" || k == "eval_seconds" || k == "spp" ||
         k == "relmse_eps" || k == "views" || k == "skipped_steps" || k == "lr";
}

/// Figures of one run's metrics.jsonl: training loss, throughput (the train lines'
/// NAME_per_second rates) and every evaluation metric against time.
void run_curve_figures(const std::vector<Json>& lines, const std::string& time_label, Json& figures) {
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
    Json f = figure(prefix + "throughput_vs_time", "lines", "training throughput against " + time_label,
                    time_label + " [s]", "per second");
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

/// The evaluations of a training run (its metrics.jsonl eval lines) as a table: accuracy
/// against training time, with what each evaluation cost.
std::string evaluations_table(const std::vector<Json>& lines) {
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
  std::string h = "<table><tr><th>step</th><th>training time [s]</th>";
  for (const std::string& k : keys) h += format("<th>{}</th>", esc(with_unit(k)));
  h += "</tr>";
  for (const Json* l : evals) {
    auto cell = [&](const std::string& k) {
      auto v = number_at(*l, k);
      return v ? num(*v) : std::string("-");
    };
    auto step = number_at(*l, "step");
    h += format("<tr><td>{}</td><td>{}</td>", step ? format("{}", static_cast<int64_t>(*step)) : "-",
                cell("seconds"));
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
    if (v.is_number()) h += format("<tr><td class=l>{}</td><td>{}</td></tr>", esc(k), num(v.as_number()));
  return h + "</table>\n";
}

std::string run_body(const fs::path& run, const fs::path& tmp, std::vector<std::string>& warnings) {
  const auto summary = read_json(run / "summary.json");
  if (!summary) throw InputError((run / "summary.json").string(), "unreadable summary.json");
  const Json& s = *summary;
  const std::string command = s.at("command").as_string();
  std::string body = format("<h1>{} run: {}</h1>\n", esc(command), esc(run.filename().string()));
  body += format("<p>status <b class={}>{}</b>, wall time {} s, folder <code>{}</code></p>\n",
                 esc(s.at("status").as_string()), esc(s.at("status").as_string()), num(s.at("wall_seconds").as_number()),
                 esc(fs::absolute(run).lexically_normal().string()));
  if (const Json* e = s.find("error")) body += format("<p class=warn>{}</p>", esc(e->as_string()));
  for (const char* key : {"method", "optimizer", "schedule"})
    if (const Json* v = s.find(key))
      body += format("<p><b>{}</b>: {}</p>\n", key, esc(v->as_string()));
  if (const Json* r = s.find("render"))
    for (const char* key : {"integrator", "sampler"})
      if (const Json* v = r->find(key)) body += format("<p><b>{}</b>: {}</p>\n", key, esc(v->as_string()));
  body += "<h2>Metrics</h2>\n" + metrics_table(s) + kProtocol;
  const std::vector<Json> lines = read_jsonl(run / "metrics.jsonl");
  if (const std::string evals = evaluations_table(lines); !evals.empty() && command == "train")
    body += "<h2>Evaluations during training</h2>\n" + evals;
  if (const std::string tp = throughput_table(s); !tp.empty())
    body += "<h2>Training throughput</h2>\n<p>Totals over the training time and overall rates.</p>\n" + tp;

  Json figures = Json::object();
  figures.set("figures", Json::array());
  run_curve_figures(lines, command == "render" ? "render time" : "training time", figures);
  const bool drawn = draw_figures(figures, tmp / "figures", warnings);
  if (!figures.at("figures").as_array().empty()) {
    body += "<h2>Metrics against time</h2>\n<div class=figs>\n";
    for (const Json& f : figures.at("figures").as_array()) body += figure_html(f, drawn);
    body += "</div>\n";
  }
  if (auto imgs = run_images(run, s)) {
    body += "<h2>Images</h2>\n";
    body += image_panel(imgs->first, imgs->second, tmp / "images", "run", "reference | result | error");
  } else if (fs::exists(run / "image.png")) {
    fs::create_directories(tmp / "images");
    fs::copy_file(run / "image.png", tmp / "images" / "image.png", fs::copy_options::overwrite_existing);
    body += "<h2>Image</h2><figure><img src=\"images/image.png\" alt=\"image\"></figure>\n";
  }
  body += "<h2>Config</h2>\n<pre>" + esc(read_text(run / "config.yaml")) + "</pre>\n";
  body += "<h2>Provenance</h2>\n" + provenance_html(s);
  return body;
}

// --- Sweep report --------------------------------------------------------------------------

struct Point {
  std::string key;                    ///< the axis values as text
  std::vector<std::string> values;    ///< per axis key
  std::vector<const Json*> rows;      ///< its runs (repeats)
};

std::string sweep_body(const fs::path& dir, const fs::path& tmp, std::vector<std::string>& warnings) {
  const Json plan = Json::parse_file((dir / "plan.json").string());
  const std::string command = plan.at("command").as_string();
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
      std::string k = axes[i].substr(axes[i].rfind('.') == std::string::npos ? 0 : axes[i].rfind('.') + 1);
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
      esc(axes.empty() ? "none" : join(axes, ", ")), plan.at("repeats").dump(), esc(label_of(metric_name)),
      higher ? "higher" : "lower", esc(fs::absolute(dir).lexically_normal().string()));
  body += kProtocol;

  // Series: one per value of the first axis when there are several axes.
  auto series_key = [&](const Point& p) { return axes.size() > 1 ? axes[0].substr(axes[0].rfind('.') + 1) + "=" + p.values[0] : std::string("points"); };
  std::vector<std::string> series_names;
  for (const Point& p : points)
    if (std::find(series_names.begin(), series_names.end(), series_key(p)) == series_names.end())
      series_names.push_back(series_key(p));

  Json figures = Json::object();
  figures.set("figures", Json::array());
  auto pareto_figure = [&](const std::string& name, const std::string& xkey, const std::string& title) {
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
                label_of(metric_name) + " against " + (command == "render" ? "render" : "training") + " time");
  if (command == "train") {
    pareto_figure("pareto_model_size", "parameter_mib", label_of(metric_name) + " against model size");
    pareto_figure("pareto_peak_memory", "peak_memory_mib", label_of(metric_name) + " against peak memory");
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
      auto it = std::find_if(lines.begin(), lines.end(), [&](const auto& l) { return l.first == label; });
      if (it == lines.end()) it = lines.insert(lines.end(), {label, {}});
      it->second.push_back(&p);
    }
    if (!numeric) continue;
    const std::string short_key = axes[a].substr(axes[a].rfind('.') + 1);
    Json f = figure("metric_vs_" + short_key, "lines", label_of(metric_name) + " against " + axes[a],
                    axes[a], with_unit(metric));
    std::vector<double> all_x, all_y;
    for (const auto& [label, ps] : lines) {
      std::vector<std::pair<double, Stat>> xy;
      for (const Point* p : ps) {
        Stat s = stat_at(*p, metric);
        if (s.n > 0) xy.emplace_back(*parse_number(p->values[a]), s);
      }
      std::sort(xy.begin(), xy.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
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
  // Every run's metric against time, from its metrics.jsonl (training runs).
  {
    const std::string time_label = command == "render" ? "render time" : "training time";
    Json f = figure("curves", "lines", label_of(metric_name) + " against " + time_label + ", every run",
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
  const bool drawn = draw_figures(figures, tmp / "figures", warnings);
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
      return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) < std::get<0>(b) : std::get<1>(a) > std::get<1>(b);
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
  for (const std::string& c : result_columns(rows, axes))
    if (c.rfind("metric.", 0) == 0) metric_cols.push_back(c);
  std::vector<std::string> cost_cols = {"time_seconds", "wall_seconds", "peak_memory_mib"};
  if (command == "train") cost_cols.push_back("parameter_mib");
  body += format("<h2>Points sorted by {}</h2>\n<p class=n>Mean &plusmn; sample standard deviation "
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
        images += image_panel(imgs->first, imgs->second, tmp / "images", format("p{:03}", shown),
                              format("#{} {} ({})", rank + 1, point_label(p), r->at("run").as_string()));
        ++shown;
      }
      break;
    }
  }
  if (!images.empty())
    body += "<h2>Reference | result | error map</h2>\n<p class=n>Points in the order of the table; "
            "crops show the two regions of largest error, enlarged.</p>\n" + images;

  // Every run.
  body += "<h2>All runs</h2>\n<table><tr><th class=l>run</th><th class=l>status</th>";
  const std::vector<std::string> cols = result_columns(rows, axes);
  for (size_t i = 2; i < cols.size(); ++i) body += format("<th>{}</th>", esc(with_unit(cols[i])));
  body += "</tr>\n";
  for (const Json& r : rows) {
    const std::string name = r.at("run").as_string(), st = r.at("status").as_string();
    body += format("<tr><td class=l><a href=\"../runs/{}/\">{}</a></td><td class=\"l {}\">{}</td>",
                   esc(name), esc(name), esc(st), esc(st));
    for (size_t i = 2; i < cols.size(); ++i) {
      const Json* v = r.find(cols[i]);
      std::string text = !v ? "" : v->is_number() ? num(v->as_number()) : v->is_string() ? v->as_string() : v->dump();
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

}  // namespace

fs::path report_python() {
  if (const char* p = std::getenv("NRLAB_PYTHON"); p && *p) return p;
  // Debian's interpreter has python3-matplotlib; another python3 earlier on PATH may not.
  if (fs::exists("/usr/bin/python3")) return "/usr/bin/python3";
  return "python3";
}

fs::path report_figures_script() {
  if (const char* p = std::getenv("NRLAB_FIGURES_SCRIPT"); p && *p) return p;
  const fs::path built_in = fs::path(NRLAB_SOURCE_DIR) / "scripts" / "report" / "figures.py";
  if (!std::string(NRLAB_SOURCE_DIR).empty() && fs::exists(built_in)) return built_in;
  // Next to the binary's checkout: build/bin/nrlab -> scripts/report/figures.py.
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path guess = self.parent_path().parent_path().parent_path() / "scripts" / "report" / "figures.py";
    if (fs::exists(guess)) return guess;
  }
  return built_in;
}

ReportResult write_report(const fs::path& dir_in, const fs::path& out_in) {
  const fs::path dir = fs::absolute(dir_in).lexically_normal();
  const bool sweep = fs::exists(dir / "plan.json");
  if (!sweep && !fs::exists(dir / "summary.json"))
    throw InputError(dir.string(), "neither a run folder (summary.json) nor a sweep folder (plan.json)");
  const fs::path out = fs::absolute(out_in.empty() ? dir / "report" : out_in).lexically_normal();
  // Assemble under a temporary name next to the destination, then swap it in.
  const fs::path tmp = out.parent_path() / format(".{}.tmp-{}", out.filename().string(), getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp);
  ReportResult result;
  try {
    std::string body = sweep ? sweep_body(dir, tmp, result.warnings) : run_body(dir, tmp, result.warnings);
    for (const std::string& w : result.warnings) body += format("<p class=warn>{}</p>\n", esc(w));
    body += format("<p class=n>Written by nrlab report on {}.</p>\n", iso_time());
    write_file_atomic(tmp / "index.html", page(format("nrlab report: {}", dir.filename().string()), body));
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  // Links inside the page are relative to DIR/report; a report elsewhere still works for
  // everything it holds itself.
  fs::remove_all(out, ec);
  fs::rename(tmp, out);
  result.index = out / "index.html";
  for (const std::string& w : result.warnings) log_warn("report: {}", w);
  return result;
}

}  // namespace nrlab
