// Shared test helpers: a scratch folder per test, access to the source tree.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/fs.h"
#include "core/math/vector.h"

namespace nrlab::testing {

/// The repository root (for configs/ and datasets/fixtures/).
std::filesystem::path source_dir();

/// A fresh empty folder for the current test, under the build tree; removed when destroyed
/// unless NRLAB_KEEP_TEST_OUTPUT is set.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  const std::filesystem::path& path() const { return m_path; }
  std::filesystem::path operator/(const std::string& name) const { return m_path / name; }
  /// Writes a text file inside the folder and returns its path.
  std::filesystem::path write(const std::string& name, const std::string& content) const;

 private:
  std::filesystem::path m_path;
};

/// Collects the warnings logged while it is alive (and keeps them off stderr).
struct LogCapture {
  LogCapture();
  ~LogCapture();
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  /// Number of warnings containing `s`.
  size_t count(std::string_view s) const;
  std::vector<std::string> warnings;
};

/// Standard base64 (RFC 4648, with padding), for data URIs in test files.
std::string base64(const std::string& bytes);

/// EXPECTs every component of `a` within `tol` of `b` (failures print both vectors).
inline void expect_near(const Vec3f& a, const Vec3f& b, float tol = 1e-5f) {
  EXPECT_TRUE(std::fabs(a.x - b.x) <= tol && std::fabs(a.y - b.y) <= tol &&
              std::fabs(a.z - b.z) <= tol)
      << a << " vs " << b << " (tolerance " << tol << ")";
}

/// EXPECT that `statement` throws E whose what() contains `substring`.
#define NR_EXPECT_THROW_MSG(statement, E, substring)                           \
  do {                                                                         \
    try {                                                                      \
      statement;                                                               \
      ADD_FAILURE() << "expected " #E " containing \"" << (substring) << "\""; \
    } catch (const E& nr_e_) {                                                 \
      EXPECT_NE(std::string(nr_e_.what()).find(substring), std::string::npos)  \
          << "message: " << nr_e_.what();                                      \
    }                                                                          \
  } while (false)

}  // namespace nrlab::testing
