#include "processes.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::TestFolder;

TEST(Processes, ExitStatusTheShellsWay) {
    EXPECT_EQ(exitStatus(0), 0);
    EXPECT_EQ(exitStatus(3 << 8), 3);  // exited with 3
    EXPECT_EQ(exitStatus(9), 128 + 9); // killed by SIGKILL
}

TEST(Processes, CaptureOutputErrorAndStatus) {
    const Captured c = capture({"sh", "-c", "printf 'out\\n'; printf 'err' >&2; exit 3"});
    EXPECT_EQ(c.status, 3);
    EXPECT_EQ(c.out, "out\n");
    EXPECT_EQ(c.err, "err");
}

TEST(Processes, CaptureMoreThanAPipeHoldsOnBothStreams) {
    const Captured c = capture({"sh", "-c",
                                "head -c 300000 /dev/zero | tr '\\0' a; "
                                "head -c 200000 /dev/zero | tr '\\0' b >&2"});
    EXPECT_EQ(c.status, 0);
    EXPECT_EQ(c.out, std::string(300000, 'a'));
    EXPECT_EQ(c.err, std::string(200000, 'b'));
}

TEST(Processes, CaptureGivesNoInput) {
    const Captured c = capture({"cat"});
    EXPECT_EQ(c.status, 0);
    EXPECT_EQ(c.out, "");
}

TEST(Processes, CaptureASignal) {
    EXPECT_EQ(capture({"sh", "-c", "kill -9 $$"}).status, 137);
}

TEST(Processes, CaptureAProgramThatIsNotThere) {
    const Captured c = capture({"deepfarm-no-such-program", "x"});
    EXPECT_EQ(c.status, -1);
    EXPECT_EQ(c.out, "");
    EXPECT_EQ(c.err, "deepfarm-no-such-program: cannot run it: No such file or directory");
}

TEST(Processes, StartLoggedAppendsBothStreams) {
    TestFolder dir;
    const std::string log = dir / "task.out";
    for (const char* word : {"one", "two"}) {
        const pid_t pid = startLogged(
            {"sh", "-c", std::string("echo ") + word + "; echo " + word + "-err >&2; exit 2"}, log);
        int wstatus = 0;
        ASSERT_EQ(::waitpid(pid, &wstatus, 0), pid);
        EXPECT_EQ(exitStatus(wstatus), 2);
    }
    EXPECT_EQ(readText(log), "one\none-err\ntwo\ntwo-err\n");
    EXPECT_EQ(errorOf([&] { startLogged({dir / "missing.sh"}, log); }),
              dir / "missing.sh" + ": cannot run it: No such file or directory");
}

TEST(Processes, FirstLine) {
    EXPECT_EQ(firstLine("one\ntwo\n"), "one");
    EXPECT_EQ(firstLine("\n \t  first line\nsecond"), "first line");
    EXPECT_EQ(firstLine("only"), "only");
    EXPECT_EQ(firstLine(" \n\t\n"), "");
    EXPECT_EQ(firstLine(""), "");
}

} // namespace
} // namespace deepfarm
