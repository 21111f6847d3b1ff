// `cairn inspect` and `cairn convert` on a FIFO (issue 20): refused at open with one
// line naming the file, never blocked (the check is in core's common file opening).
#include <cstdio>
#include <cstdlib>
#include <string>

#include <sys/stat.h>
#include <sys/wait.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace {

using ::testing::HasSubstr;

TEST(FifoReliabilityE2E, InspectAndConvertRefuseAFifoWithoutBlocking) {
  cairn::testing::TempDir tmp("rel_fifo_e2e");
  const std::string fifo = tmp.file("snap.h5");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  for (const std::string& args : {"inspect " + fifo, "inspect " + fifo + " --json", "convert " + fifo + " " + tmp.file("out.h5")}) {
    // `timeout` ends a blocked command with 124; a refusal exits 1 at once.
    const std::string cmd = "sh -c 'exec timeout 20 " + std::string(CAIRN_BINARY) + " " + args + "'";
    const std::string err_file = tmp.file("err");
    const int status = std::system((cmd + " 2>" + err_file + " >/dev/null").c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1) << args;
    std::FILE* f = std::fopen(err_file.c_str(), "r");
    ASSERT_NE(f, nullptr);
    char buf[512] = {0};
    const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    const std::string err(buf, n);
    EXPECT_THAT(err, HasSubstr("cairn: " + fifo + ": is not a regular file")) << args;
  }
}

}  // namespace
