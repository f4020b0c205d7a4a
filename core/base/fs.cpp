#include "core/base/fs.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "core/base/error.h"
#include "core/base/format.h"

namespace nrlab {

namespace {
std::atomic<int> g_temp_counter{0};
}

AtomicFile::AtomicFile(fs::path final_path) : m_final(std::move(final_path)) {
  fs::path dir = m_final.parent_path();
  if (!dir.empty()) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw InputError(dir.string(), "cannot create folder: " + ec.message());
  }
  // ".name.tmp-<pid>-<n>.ext": hidden, unique per process and call, same extension.
  std::string name = format(".{}.tmp-{}-{}{}", m_final.stem().string(), static_cast<int>(getpid()),
                            g_temp_counter.fetch_add(1), m_final.extension().string());
  m_temp = dir / name;
}

AtomicFile::~AtomicFile() {
  if (!m_committed) {
    std::error_code ec;
    fs::remove(m_temp, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(m_temp, m_final, ec);
  if (ec) throw InputError(m_final.string(), "cannot write file: " + ec.message());
  m_committed = true;
}

void write_file_atomic(const fs::path& path, std::string_view content) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out)
      throw InputError(path.string(), std::string("cannot write file: ") + std::strerror(errno));
  }
  file.commit();
}

std::string read_file(const fs::path& path) {
  require_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string(), std::string("cannot open file: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), "read error");
  return ss.str();
}

void require_file(const fs::path& path, std::string_view what) {
  std::error_code ec;
  auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw InputError(path.string(), std::string(what) + " not found");
  if (!fs::is_regular_file(status))
    throw InputError(path.string(), std::string(what) + " is not a regular file");
}

fs::path resolve_relative(const fs::path& path, const fs::path& relative_to_file) {
  if (path.is_absolute() || relative_to_file.empty()) return path;
  return (relative_to_file.parent_path() / path).lexically_normal();
}

}  // namespace nrlab
