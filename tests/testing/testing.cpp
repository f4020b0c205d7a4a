#include "tests/testing/testing.h"

#include <cstdlib>
#include <fstream>

#include <unistd.h>

#include "core/base/log.h"

namespace nrlab::testing {

std::filesystem::path source_dir() {
  return NRLAB_SOURCE_DIR;
}

ScratchDir::ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  for (char& c : name)
    if (c == '/') c = '_';
  m_path = std::filesystem::path(NRLAB_BINARY_DIR) / "test-scratch" /
           (name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(m_path);
  std::filesystem::create_directories(m_path);
}

ScratchDir::~ScratchDir() {
  if (!std::getenv("NRLAB_KEEP_TEST_OUTPUT")) {
    std::error_code ec;
    std::filesystem::remove_all(m_path, ec);
  }
}

std::filesystem::path ScratchDir::write(const std::string& name, const std::string& content) const {
  auto p = m_path / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << content;
  return p;
}

LogCapture::LogCapture() {
  set_log_sink([this](LogLevel l, std::string_view m) {
    if (l == LogLevel::Warn) warnings.emplace_back(m);
  });
}

LogCapture::~LogCapture() {
  set_log_sink({});
}

size_t LogCapture::count(std::string_view s) const {
  size_t n = 0;
  for (const auto& w : warnings) n += w.find(s) != std::string::npos;
  return n;
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = static_cast<uint32_t>(static_cast<uint8_t>(in[i])) << 16;
    if (i + 1 < in.size()) v |= static_cast<uint32_t>(static_cast<uint8_t>(in[i + 1])) << 8;
    if (i + 2 < in.size()) v |= static_cast<uint8_t>(in[i + 2]);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[v & 63] : '=';
  }
  return out;
}

}  // namespace nrlab::testing
