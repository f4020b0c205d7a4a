#include "core/experiment/report/figures.h"

#include <algorithm>
#include <cstdlib>

#include <sys/wait.h>

#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/experiment/report/files.h"
#include "core/experiment/report/page.h"

namespace nrlab::report {

namespace fs = std::filesystem;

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

std::string scale_for(const std::vector<double>& v) {
  if (v.empty()) return "linear";
  double lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
  return lo > 0 && hi / lo > 20 ? "log" : "linear";
}

bool draw_figures(const Json& spec, const fs::path& dir, const ReportOptions& options,
                  std::vector<std::string>& warnings) {
  if (spec.at("figures").as_array().empty()) return true;
  fs::create_directories(dir);
  const fs::path spec_file = dir / "figures.json";
  write_file_atomic(spec_file, spec.dump(1) + "\n");
  const fs::path& script = options.figures_script;
  if (script.empty() || !fs::exists(script)) {
    warnings.push_back(script.empty() ? std::string("figures skipped: no figure script was given")
                                      : format("figures skipped: {} not found", script.string()));
    return false;
  }
  const fs::path log = dir / "figures.log";
  auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  const std::string cmd =
      format("{} {} {} {} > {} 2>&1", quote(options.python.string()), quote(script.string()),
             quote(spec_file.string()), quote(dir.string()), quote(log.string()));
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0) {
    std::string tail = read_text(log);
    if (tail.size() > 600) tail = tail.substr(tail.size() - 600);
    warnings.push_back(
        format("figures failed ({} exited with {}): {}", script.filename().string(), code, tail));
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

}  // namespace nrlab::report
