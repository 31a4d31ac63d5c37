// What every tool shares: the common options, one error path, progress on stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace deeptools {

struct CommonOptions {
    int threads = 0; ///< 0 = all cores
    bool force = false;
    bool quiet = false;
};

/// A CLI11 app with the toolkit's conventions: a description, an example in the footer, and
/// --version.
void setUpApp(CLI::App& app, const std::string& example);

/// Adds --threads; with `output` also --force; with `progress` also --quiet.
void addCommonOptions(CLI::App& app, CommonOptions& o, bool output = true, bool progress = false);

/// Sets ReadOptions::part or partName from a --part value: digits are an index, else a name.
void setPart(deep::ReadOptions& options, const std::string& part);
/// The size of the files together, in MB (10^6 bytes); files that cannot be sized count 0.
double fileMegabytes(const std::vector<std::string>& paths);

/// ReadOptions for a --part value and --threads.
deep::ReadOptions readOptions(const std::string& part, int threads);

/// Adds --max-pieces-per-pixel and --max-steps-per-pixel (deep::WorkLimits; 0 = no limit).
void addWorkLimitOptions(CLI::App& app, deep::WorkLimits& limits);

/// Runs `f`; a deep::Error from it comes back with "path: " in front, so that an operation's
/// error (a pixel over a work limit) names the file it came from.
template <class F>
decltype(auto) namingFile(const std::string& path, F&& f) {
    try {
        return f();
    } catch (const deep::Error& e) {
        throw deep::Error(path + ": " + e.what());
    }
}

/// Parses the command line and runs `body`. Usage errors print one line (plus "Run with --help")
/// and return 2; a deep::Error or any other exception prints "tool: message" and returns 1.
/// --threads N limits the TBB arena the body runs in.
int runTool(CLI::App& app, int argc, char** argv, const CommonOptions* common,
            const std::function<int()>& body);

/// A one-line progress bar on stderr, drawn only when stderr is a terminal and not quiet.
/// Safe to advance from many threads.
class Progress {
public:
    /// `total` 0: taken from the operation through callback().
    Progress(const std::string& label, std::size_t total, bool quiet);
    ~Progress();
    void advance(std::size_t n = 1);
    /// The hook a library operation's options take (deep/run_options.h): draws the operation's
    /// done / total; never cancels.
    deep::ProgressCallback callback();
    void finish();
    /// Also shows the units done (e.g. "rows") and the rate over `megabytes` of input in MB/s.
    void showRate(const std::string& unit, double megabytes);

private:
    void draw(std::size_t done);
    std::string unit_;
    double megabytes_ = 0.0;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    std::string label_;
    std::atomic<std::size_t> total_;
    bool enabled_;
    std::atomic<std::size_t> done_{0};
    std::atomic<int> lastPercent_{-1};
    bool finished_ = false;
};

} // namespace deeptools
