#include "tests/testing/testing.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>

namespace nrlab::testing {

std::filesystem::path source_dir() { return NRLAB_SOURCE_DIR; }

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

}  // namespace nrlab::testing
