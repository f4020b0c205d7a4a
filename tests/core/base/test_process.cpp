// run_process: output streamed line by line (newlines and carriage returns end lines) to the
// callback and the log, exit codes and signals, the environment, and a program that is not
// there.
#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/process.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(Process, StreamsLinesToTheCallbackAndTheLog) {
  testing::ScratchDir dir;
  std::vector<std::string> lines;
  ProcessOptions o;
  o.log = dir / "out.log";
  o.on_line = [&](const std::string& l) { lines.push_back(l); };
  o.keep_output = true;
  const ProcessResult r =
      run_process({"sh", "-c", "echo first; printf 'a\\rb\\n'; echo to-stderr >&2; printf tail; exit 3"}, o);
  EXPECT_TRUE(r.started);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(lines, (std::vector<std::string>{"first", "a", "b", "to-stderr", "tail"}));
  EXPECT_EQ(read_file(dir / "out.log"), "first\na\rb\nto-stderr\ntail");
  EXPECT_EQ(r.output, read_file(dir / "out.log"));
}

TEST(Process, EnvironmentSignalsAndMissingPrograms) {
  ProcessOptions o;
  o.keep_output = true;
  o.env = {{"NRLAB_PROCESS_TEST", "value with spaces"}};
  ProcessResult r = run_process({"sh", "-c", "echo \"$NRLAB_PROCESS_TEST\""}, o);
  EXPECT_EQ(r.output, "value with spaces\n");
  EXPECT_EQ(run_process({"sh", "-c", "kill -9 $$"}).exit_code, 128 + 9);
  r = run_process({"/nonexistent/program", "-h"});
  EXPECT_FALSE(r.started);
  EXPECT_EQ(r.exit_code, 127);
  testing::ScratchDir dir;
  ProcessOptions bad;
  bad.log = dir / "missing-folder" / "x.log";
  NR_EXPECT_THROW_MSG(run_process({"true"}, bad), InputError, "cannot create the log file");
}

TEST(Process, CommandLinesQuoteWhatAShellWouldSplit) {
  EXPECT_EQ(command_line({"colmap", "mapper", "--image_path", "my photos/", "it's"}),
            "colmap mapper --image_path 'my photos/' 'it'\\''s'");
  EXPECT_EQ(command_line({"a", ""}), "a ''");
}

}  // namespace
}  // namespace nrlab
