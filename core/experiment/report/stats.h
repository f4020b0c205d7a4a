// Numbers in reports: means and sample standard deviations over repeats, number formatting
// for tables, and the labels and units of metrics and result columns.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/base/json.h"

namespace nrlab::report {

/// The unit of a metric or column ("metric.psnr" -> "dB", "..._seconds" -> "s",
/// "..._mib" -> "MiB"), for table headers and axis labels; empty when unknown.
std::string unit_of(const std::string& name);

/// The display name of a metric or column ("metric.psnr_srgb" -> "PSNR (sRGB)",
/// "parameter_mib" -> "model size"); the name itself when it has none.
std::string label_of(const std::string& name);

/// label_of() with the unit in brackets ("RMSE [linear radiance]").
std::string with_unit(const std::string& name);

/// A number for tables: 4 significant digits, scientific for very small or large values;
/// "NaN", "inf", "-inf" for non-finite ones.
std::string num(double v);

/// The mean and sample standard deviation of `n` values.
struct Stat {
  double mean = 0, sd = 0;
  int n = 0;
};

/// The statistics of `v` (sd 0 for a single value; n 0 for none).
Stat stat_of(const std::vector<double>& v);

/// "mean &plusmn; sd (n=N)" in HTML; the mean alone for one value; a dash for none.
std::string stat_text(const Stat& s);

/// The finite number at `key` of a JSON object, if there is one.
std::optional<double> number_at(const Json& row, const std::string& key);

/// `s` as a finite number (an axis value's YAML text), if it is one.
std::optional<double> parse_number(const std::string& s);

}  // namespace nrlab::report
