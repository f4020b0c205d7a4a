#include "core/experiment/report/stats.h"

#include <cmath>
#include <map>

#include "core/base/format.h"
#include "core/config/config.h"

namespace nrlab::report {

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
  static const std::map<std::string, std::string> names = {{"psnr", "PSNR"},
                                                           {"psnr_srgb", "PSNR (sRGB)"},
                                                           {"ssim", "SSIM"},
                                                           {"ssim_srgb", "SSIM (sRGB)"},
                                                           {"rmse", "RMSE"},
                                                           {"mse", "MSE"},
                                                           {"relmse", "relMSE"},
                                                           {"time_seconds", "time"},
                                                           {"wall_seconds", "wall time"},
                                                           {"peak_memory_mib", "peak memory"},
                                                           {"parameter_mib", "model size"},
                                                           {"loss", "training loss"}};
  auto it = names.find(n);
  return it == names.end() ? n : it->second;
}

std::string with_unit(const std::string& name) {
  const std::string u = unit_of(name);
  return label_of(name) + (u.empty() ? "" : " [" + u + "]");
}

std::string num(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "NaN" : (v > 0 ? "inf" : "-inf");
  const double a = std::fabs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) return format("{:.3e}", v);
  if (a >= 100) return format("{:.1f}", v);
  return format("{:.4g}", v);
}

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

}  // namespace nrlab::report
