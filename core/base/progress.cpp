#include "core/base/progress.h"

#include <cmath>
#include <cstdio>

#include <unistd.h>

#include "core/base/format.h"
#include "core/base/log.h"

namespace nrlab {

namespace {
// The one bar that currently owns the terminal line (bars do not nest on a terminal).
std::atomic<ProgressBar*> g_active{nullptr};
constexpr int64_t kRedrawIntervalNs = 100'000'000;
constexpr int kBarWidth = 24;

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Serializes everything written to the terminal by bars and the logger.
std::mutex& terminal_mutex() {
  static std::mutex m;
  return m;
}

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

std::string human_number(double value) {
  const char* prefixes[] = {"", " k", " M", " G", " T"};
  int p = 0;
  double v = std::fabs(value);
  while (v >= 999.5 && p < 4) {
    v /= 1000.0;
    ++p;
  }
  int decimals = v >= 99.95 ? 0 : (v >= 9.995 ? 1 : 2);
  if (p == 0 && std::floor(v) == v) decimals = 0;
  return (value < 0 ? "-" : "") + fixed(v, decimals) + prefixes[p];
}

std::string human_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) return fixed(seconds, seconds < 10 ? 1 : 0) + " s";
  auto total = static_cast<int64_t>(std::llround(seconds));
  if (total < 3600) {
    return format("{} min {:02d} s", total / 60, static_cast<int>(total % 60));
  }
  return format("{} h {:02d} min", total / 3600, static_cast<int>((total % 3600) / 60));
}

ProgressBar::ProgressBar(std::string label, int64_t total, std::string unit, Mode mode)
    : m_label(std::move(label)),
      m_unit(std::move(unit)),
      m_total(total > 0 ? total : 1),
      m_mode(mode),
      m_start(std::chrono::steady_clock::now()) {
  if (m_mode == Mode::Auto) {
    if (log_level() > LogLevel::Info)
      m_mode = Mode::Silent;
    else
      m_mode = isatty(fileno(stderr)) ? Mode::Terminal : Mode::Lines;
  }
  if (m_mode == Mode::Terminal) {
    ProgressBar* expected = nullptr;
    // A second bar while one is active falls back to line mode rather than fighting over the line.
    std::lock_guard lock(terminal_mutex());
    if (!g_active.compare_exchange_strong(expected, this)) m_mode = Mode::Lines;
  }
}

ProgressBar::~ProgressBar() {
  done();
}

void ProgressBar::set_postfix(const std::string& text) {
  std::lock_guard lock(m_mutex);
  m_postfix = text;
}

std::string ProgressBar::status_line() const {
  int64_t n = completed();
  double frac = std::min(1.0, static_cast<double>(n) / static_cast<double>(m_total));
  double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  double rate = elapsed > 0 ? static_cast<double>(n) / elapsed : 0.0;
  double eta = rate > 0 ? static_cast<double>(m_total - n) / rate : INFINITY;
  std::string postfix;
  {
    std::lock_guard lock(m_mutex);
    postfix = m_postfix;
  }
  std::string line = format("{} {:>3}% ", m_label, static_cast<int>(frac * 100.0));
  if (m_mode == Mode::Terminal) {
    int filled = static_cast<int>(frac * kBarWidth);
    line += "[" + std::string(filled, '#') + std::string(kBarWidth - filled, ' ') + "] ";
  }
  line += format("{}/{} {}, {} {}/s", human_number(static_cast<double>(n)),
                 human_number(static_cast<double>(m_total)), m_unit, human_number(rate), m_unit);
  if (n < m_total)
    line += ", ETA " + human_duration(eta);
  else
    line += ", " + human_duration(elapsed);
  if (!postfix.empty()) line += ", " + postfix;
  return line;
}

void ProgressBar::draw_terminal() {
  std::string line = status_line();
  std::fprintf(stderr, "\r\033[K%s", line.c_str());
  std::fflush(stderr);
}

void ProgressBar::update(int64_t n) {
  int64_t done = m_done.fetch_add(n, std::memory_order_relaxed) + n;
  if (m_mode == Mode::Silent) return;
  if (m_mode == Mode::Lines) {
    int decile = static_cast<int>(std::min<int64_t>(10, done * 10 / m_total));
    int last = m_last_decile.load(std::memory_order_relaxed);
    // Only one thread wins each decile, so each 10% line is printed once.
    while (decile > last && decile < 10) {
      if (m_last_decile.compare_exchange_weak(last, decile)) {
        log_info("{}", status_line());
        break;
      }
    }
    return;
  }
  int64_t t = now_ns();
  int64_t last = m_last_draw_ns.load(std::memory_order_relaxed);
  if (t - last < kRedrawIntervalNs) return;
  if (!m_last_draw_ns.compare_exchange_strong(last, t)) return;
  std::lock_guard lock(terminal_mutex());
  if (g_active.load() == this) draw_terminal();
}

void ProgressBar::done() {
  {
    std::lock_guard lock(m_mutex);
    if (m_finished) return;
    m_finished = true;
  }
  if (m_mode == Mode::Silent) return;
  if (m_mode == Mode::Terminal) {
    {
      std::lock_guard lock(terminal_mutex());
      draw_terminal();
      std::fprintf(stderr, "\n");
      g_active.store(nullptr);
    }
    return;
  }
  log_info("{}", status_line());
}

namespace detail {

void write_terminal(const std::function<void()>& write) {
  std::lock_guard lock(terminal_mutex());
  ProgressBar* bar = g_active.load();
  if (bar) std::fprintf(stderr, "\r\033[K");
  write();
  if (bar) bar->draw_terminal();
}

}  // namespace detail

}  // namespace nrlab
