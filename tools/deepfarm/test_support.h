// For the unit tests: a fresh folder removed with everything in it when the test ends, small file
// helpers, the message of a deep::Error, and stand-ins for Slurm's commands first on PATH.
#pragma once

#include "farm_plan.h"
#include "tile_grid.h"

#include <deep/error.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace deepfarm::testing {

/// A submitted Slurm plan of `frames` frames (numbered from 1) into OUT, each cut into
/// columns x rows tiles of a width x height frame, tasks numbered across the frames: tile array
/// job "41", frame n's merge job 41 + n.
inline Plan submittedPlan(const std::string& out, int frames, int width, int height, int columns,
                          int rows) {
    Plan p;
    p.out = out;
    p.columns = columns;
    p.rows = rows;
    int task = 0;
    for (int n = 1; n <= frames; ++n) {
        Frame f;
        f.number = n;
        f.label = frameLabel(n);
        f.tiles = splitFrame(width, height, columns, rows);
        for (Tile& t : f.tiles) t.task = task++;
        f.arrayJob = "41";
        f.mergeJob = std::to_string(41 + n);
        p.frames.push_back(f);
    }
    return p;
}

class TestFolder {
public:
    TestFolder() {
        std::string pattern = (std::filesystem::temp_directory_path() / "deepfarm-test.XXXXXX");
        if (!::mkdtemp(pattern.data())) ADD_FAILURE() << "mkdtemp failed";
        path_ = pattern;
    }
    ~TestFolder() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    TestFolder(const TestFolder&) = delete;
    TestFolder& operator=(const TestFolder&) = delete;

    const std::string& path() const { return path_; }
    /// `name` inside the folder.
    std::string operator/(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

/// Writes `text` to `path`, creating its folder.
inline void writeText(const std::string& path, const std::string& text) {
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::ofstream(path, std::ios::binary) << text;
}

/// The whole of `path` ("" when it cannot be read).
inline std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Writes an executable bash script.
inline void writeScript(const std::string& path, const std::string& body) {
    writeText(path, "#!/bin/bash\n" + body);
    std::filesystem::permissions(path, std::filesystem::perms::owner_all |
                                           std::filesystem::perms::group_read |
                                           std::filesystem::perms::group_exec);
}

/// The message of the deep::Error `f` throws, "no error" when it throws none.
template <class F>
std::string errorOf(F&& f) {
    try {
        f();
    } catch (const deep::Error& e) {
        return e.what();
    }
    return "no error";
}

/// sbatch, scontrol, squeue and scancel stand-ins in a folder put first on PATH (restored by the
/// destructor). Each appends "NAME [ARG] [ARG]..." to log(). sbatch prints job ids 101, 102, ...
/// and fails as a bad account does on call failAt(N); scontrol reports MaxArraySize 5; squeue
/// prints squeueAnswer(OUT, ERR, STATUS).
class FakeSlurm {
public:
    FakeSlurm() {
        const char* path = std::getenv("PATH");
        oldPath_ = path ? path : "";
        ::setenv("PATH", (dir_.path() + ":" + oldPath_).c_str(), 1);
        const std::string log = "'" + dir_ / "log" + "'";
        const std::string record =
            "{ printf $(basename $0); printf ' [%s]' \"$@\"; echo; } >> " + log + "\n";
        writeScript(dir_ / "sbatch",
                    record + "n=$(( $(cat " + log +
                        ".n 2> /dev/null || echo 0) + 1 ))\n"
                        "echo $n > " +
                        log +
                        ".n\n"
                        "if [ \"$n\" = \"$(cat '" +
                        dir_ / "fail" +
                        "' 2> /dev/null)\" ]; then\n"
                        "  echo 'sbatch: error: Batch job submission failed: Invalid account' >&2\n"
                        "  exit 1\nfi\necho \"$((100 + n));cluster\"\n");
        writeScript(dir_ / "scontrol", record + "echo 'MaxArraySize            = 5'\n");
        writeScript(dir_ / "scancel", record);
        writeScript(dir_ / "squeue", record + "cat '" + dir_ / "squeue.out" +
                                         "'\n"
                                         "cat '" +
                                         dir_ / "squeue.err" +
                                         "' >&2\n"
                                         "exit $(cat '" +
                                         dir_ / "squeue.rc" + "')\n");
        squeueAnswer("", "", 0);
    }
    ~FakeSlurm() { ::setenv("PATH", oldPath_.c_str(), 1); }
    FakeSlurm(const FakeSlurm&) = delete;
    FakeSlurm& operator=(const FakeSlurm&) = delete;

    std::string log() const { return readText(dir_ / "log"); }
    void failAt(int call) { writeText(dir_ / "fail", std::to_string(call) + "\n"); }
    void squeueAnswer(const std::string& out, const std::string& err, int status) {
        writeText(dir_ / "squeue.out", out);
        writeText(dir_ / "squeue.err", err);
        writeText(dir_ / "squeue.rc", std::to_string(status) + "\n");
    }

private:
    TestFolder dir_;
    std::string oldPath_;
};

} // namespace deepfarm::testing
