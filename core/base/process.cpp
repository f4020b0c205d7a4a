#include "core/base/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "core/base/error.h"
#include "core/base/format.h"

namespace nrlab {

namespace {

/// The exit code the child uses when execvp fails (the shell's "command not found").
constexpr int kNotFound = 127;

}  // namespace

ProcessResult run_process(const std::vector<std::string>& argv, const ProcessOptions& options) {
  if (argv.empty()) throw Error("run_process: no program given");
  std::ofstream log;
  if (!options.log.empty()) {
    log.open(options.log, std::ios::binary | std::ios::trunc);
    if (!log) throw InputError(options.log.string(), "cannot create the log file");
  }
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw Error(format("pipe failed: {}", std::strerror(errno)));
  // A status pipe tells the parent whether exec succeeded: it closes on exec (CLOEXEC) or
  // receives errno from a failed exec.
  int status_fds[2];
  if (pipe2(status_fds, O_CLOEXEC) != 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(format("pipe failed: {}", std::strerror(errno)));
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw Error(format("fork failed for {}", argv.front()));
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    signal(SIGPIPE, SIG_DFL);
    for (const auto& [k, v] : options.env) setenv(k.c_str(), v.c_str(), 1);
    execvp(args[0], args.data());
    const int e = errno;
    (void)!::write(status_fds[1], &e, sizeof(e));
    _exit(kNotFound);
  }
  ::close(fds[1]);
  ::close(status_fds[1]);
  ProcessResult r;
  int exec_errno = 0;
  r.started = ::read(status_fds[0], &exec_errno, sizeof(exec_errno)) != sizeof(exec_errno);
  ::close(status_fds[0]);
  // Stream the output: lines end at \n or \r (progress bars redraw with \r).
  std::string line;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (log) log.write(buf, n).flush();
    if (options.keep_output) r.output.append(buf, static_cast<size_t>(n));
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] == '\n' || buf[i] == '\r') {
        if (options.on_line && !line.empty()) options.on_line(line);
        line.clear();
      } else {
        line += buf[i];
      }
    }
  }
  if (options.on_line && !line.empty()) options.on_line(line);
  ::close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) r.exit_code = 128 + WTERMSIG(status);
  if (!r.started && log) log << format("\nnrlab: cannot execute {}: {}\n", argv.front(), std::strerror(exec_errno));
  return r;
}

std::string command_line(const std::vector<std::string>& argv) {
  std::string out;
  for (const auto& a : argv) {
    if (!out.empty()) out += ' ';
    if (!a.empty() && a.find_first_of(" \t\"'\\$") == std::string::npos) {
      out += a;
    } else {
      out += '\'';
      for (char c : a) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
      out += '\'';
    }
  }
  return out;
}

}  // namespace nrlab
