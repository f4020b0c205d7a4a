// File helpers. Every output nrlab writes goes through AtomicFile: the data is written under a
// temporary name in the same folder and renamed over the final name only when complete, so an
// interrupted run never leaves a half-written file under the final name.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace nrlab {

namespace fs = std::filesystem;

class AtomicFile {
 public:
  /// Chooses a temporary path next to `final_path` with the same extension (image writers pick
  /// the format from it). The folder is created if needed.
  explicit AtomicFile(fs::path final_path);
  ~AtomicFile();  ///< removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const fs::path& temp_path() const { return m_temp; }
  const fs::path& final_path() const { return m_final; }
  /// Renames the temporary file over the final path (atomic on POSIX).
  void commit();

 private:
  fs::path m_final;
  fs::path m_temp;
  bool m_committed = false;
};

/// Writes `content` atomically.
void write_file_atomic(const fs::path& path, std::string_view content);

/// Reads a whole file; InputError naming the file when it is missing or unreadable.
std::string read_file(const fs::path& path);

/// Throws InputError ("<what> not found") unless `path` is an existing regular file.
void require_file(const fs::path& path, std::string_view what = "file");

/// `path` resolved against the folder of `relative_to_file` unless it is absolute.
fs::path resolve_relative(const fs::path& path, const fs::path& relative_to_file);

}  // namespace nrlab
