#include "cli.h"

#include <deep/error.h>
#include <deep/version.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <unistd.h>

namespace deeptools {

void setUpApp(CLI::App& app, const std::string& example) {
    app.footer("Example:\n  " + example);
    app.set_version_flag("--version", std::string("libdeep ") + deep::versionString());
    app.get_formatter()->column_width(34);
}

void addCommonOptions(CLI::App& app, CommonOptions& o, bool output, bool progress) {
    app.add_option("--threads", o.threads, "Worker threads (0 = all cores)")
        ->check(CLI::NonNegativeNumber);
    if (output) app.add_flag("--force", o.force, "Overwrite an existing output file");
    if (progress) app.add_flag("-q,--quiet", o.quiet, "No progress on stderr");
}

void addWorkLimitOptions(CLI::App& app, deep::WorkLimits& limits) {
    app.add_option(
           "--max-pieces-per-pixel", limits.maxPiecesPerPixel,
           "Refuse a pixel whose overlapping samples would be cut into more pieces (0 = no limit)")
        ->capture_default_str();
    app.add_option("--max-steps-per-pixel", limits.maxStepsPerPixel,
                   "Refuse a pixel whose overlapping samples would cost more compositing steps (0 "
                   "= no limit)")
        ->capture_default_str();
}

void setPart(deep::ReadOptions& options, const std::string& part) {
    if (part.empty()) return;
    if (part.find_first_not_of("0123456789") == std::string::npos && part.size() < 9)
        options.part = std::stoi(part);
    else
        options.partName = part;
}

deep::ReadOptions readOptions(const std::string& part, int threads) {
    deep::ReadOptions ro;
    ro.threads = threads;
    setPart(ro, part);
    return ro;
}

namespace {

// One printable line: damaged files put control bytes and newlines into library messages.
std::string oneLine(const std::string& s) {
    std::string out;
    for (unsigned char c : s) {
        if (c >= 0x20 && c != 0x7f)
            out += char(c); // UTF-8 file names stay readable
        else {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out += buf;
        }
    }
    return out;
}

} // namespace

int runTool(CLI::App& app, int argc, char** argv, const CommonOptions* common,
            const std::function<int()>& body) {
    const std::string name = app.get_name();
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "%s: %s\nRun with --help for usage.\n", name.c_str(), e.what());
        return 2;
    }
    try {
        const int threads = common ? common->threads : 0;
        if (threads > 0) {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                      std::size_t(threads));
            tbb::task_arena arena(threads);
            int rc = 0;
            arena.execute([&] { rc = body(); });
            return rc;
        }
        return body();
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "%s: out of memory\n", name.c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), oneLine(e.what()).c_str());
    }
    return 1;
}

double fileMegabytes(const std::vector<std::string>& paths) {
    double bytes = 0.0;
    for (const std::string& p : paths) {
        std::error_code ec;
        const auto size = std::filesystem::file_size(p, ec);
        if (!ec) bytes += double(size);
    }
    return bytes / 1e6;
}

Progress::Progress(const std::string& label, std::size_t total, bool quiet)
    : label_(label), total_(total), enabled_(!quiet && ::isatty(2)) {}

Progress::~Progress() {
    finish();
}

void Progress::advance(std::size_t n) {
    if (!enabled_) return;
    draw(done_ += n);
}

deep::ProgressCallback Progress::callback() {
    return [this](std::size_t done, std::size_t total) {
        if (enabled_ && total > 0) {
            total_ = total;
            draw(done);
        }
        return true;
    };
}

void Progress::draw(std::size_t done) {
    const std::size_t total = total_;
    if (total == 0) return;
    const int percent = int(100 * std::min(done, total) / total);
    int last = lastPercent_.load();
    if (percent <= last || !lastPercent_.compare_exchange_strong(last, percent)) return;
    const int width = 30, filled = percent * width / 100;
    std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%", label_.c_str(), filled,
                 "##############################", width - filled, "", percent);
    if (!unit_.empty()) {
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        const double rate =
            seconds > 0.0 ? megabytes_ * double(std::min(done, total)) / double(total) / seconds
                          : 0.0;
        std::fprintf(stderr, " %zu/%zu %s, %.0f MB/s ", std::min(done, total), total,
                     unit_.c_str(), rate);
    }
    std::fflush(stderr);
}

void Progress::showRate(const std::string& unit, double megabytes) {
    unit_ = unit;
    megabytes_ = megabytes;
    start_ = std::chrono::steady_clock::now();
}

void Progress::finish() {
    if (!enabled_ || finished_) return;
    finished_ = true;
    if (total_ == 0) return; // nothing was drawn
    draw(total_);
    std::fprintf(stderr, "\n");
}

} // namespace deeptools
