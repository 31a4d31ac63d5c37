// exrdeepview: a deep-pixel inspector in the browser. Reads the deep files named on the command
// line and serves a single page (tools/exrdeepview/inspector) over HTTP on 127.0.0.1 that shows
// their flattens, sample maps, pixels, subpixels and differences (docs/inspector.md).
#include "cli.h"
#include "server.h"

#include <deep/exr_io.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <pthread.h>
#include <thread>
#include <unistd.h>

#ifndef EXRDEEPVIEW_SOURCE_PAGE_DIR
#define EXRDEEPVIEW_SOURCE_PAGE_DIR ""
#endif

namespace {

std::string exeDir() {
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return ".";
    std::string p(buf, std::size_t(n));
    return p.substr(0, p.rfind('/'));
}

// The page: installed beside the tools (<prefix>/share/libdeep/inspector), else the source tree.
std::string pageDir() {
    const std::string installed = exeDir() + "/../share/libdeep/inspector";
    if (access((installed + "/index.html").c_str(), R_OK) == 0) return installed;
    return EXRDEEPVIEW_SOURCE_PAGE_DIR;
}

exrdeepview::LoadedFile load(const std::string& path, const std::string& part, int threads) {
    exrdeepview::LoadedFile f;
    f.path = path;
    f.name = path.substr(path.rfind('/') == std::string::npos ? 0 : path.rfind('/') + 1);
    const auto start = std::chrono::steady_clock::now();
    try {
        f.image = std::make_shared<const deep::DeepImage>(
            deep::readDeepImage(path, deeptools::readOptions(part, threads)));
    } catch (const std::exception& e) {
        f.error = e.what();
    }
    f.openMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return f;
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"Serves a deep-pixel inspector for deep OpenEXR files in the browser: flattened\n"
                 "image (filter, exposure, legacy), sample and flag maps, the samples, masks and\n"
                 "transmittance of any pixel, depth slicing and A/B comparison. Binds 127.0.0.1;\n"
                 "open the printed URL (it carries a random token). Ctrl-C stops it.",
                 "exrdeepview"};
    deeptools::setUpApp(app, "exrdeepview render.exr rerender.exr --port 8080");
    deeptools::CommonOptions common;
    std::vector<std::string> files;
    std::string part, bind = "127.0.0.1";
    int port = 0;
    bool check = false;
    app.add_option("files", files, "Deep EXR files (served by their index, 0 first)")->required();
    app.add_option("--part", part, "Part index or name in each file (default: 0)");
    app.add_option("--port", port, "TCP port (default: a free one)")->check(CLI::Range(0, 65535));
    app.add_option("--bind", bind,
                   "Address to listen on (default 127.0.0.1; any other is "
                   "reachable by others on the network)");
    app.add_flag("--check", check,
                 "Open the files and exit without serving: 1 with the error of the first "
                 "that cannot be read (for scripts, before handing files to a browser)");
    deeptools::addCommonOptions(app, common, false);
    return deeptools::runTool(app, argc, argv, &common, [&] {
        // Ctrl-C and SIGTERM go to one thread that stops the server; block them everywhere else
        // (threads started from here inherit the mask).
        sigset_t stopSignals;
        sigemptyset(&stopSignals);
        sigaddset(&stopSignals, SIGINT);
        sigaddset(&stopSignals, SIGTERM);
        pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);

        if (bind != "127.0.0.1" && bind != "::1" && bind != "localhost")
            std::fprintf(stderr,
                         "exrdeepview: warning: listening on %s: anyone who can reach it and "
                         "learns the URL can read these files\n",
                         bind.c_str());
        if (bind == "localhost") bind = "127.0.0.1";
        std::vector<exrdeepview::LoadedFile> loaded;
        for (const auto& f : files) {
            loaded.push_back(load(f, part, common.threads));
            const auto& l = loaded.back();
            if (l.image)
                std::fprintf(stderr, "exrdeepview: %s: %zu samples, opened in %.0f ms\n", f.c_str(),
                             l.image->sampleCount(), l.openMs);
            else if (check)
                throw deep::Error(l.error); // one line, as every tool reports an error
            else
                std::fprintf(stderr, "exrdeepview: %s (shown as an error in the page)\n",
                             l.error.c_str());
        }
        if (check) return 0;
        exrdeepview::ServerOptions so;
        so.bind = bind;
        so.port = port;
        so.threads = common.threads;
        so.pageDir = pageDir();
        so.threeJs = "/usr/share/javascript/three/three.min.js";
        exrdeepview::Server server(std::move(loaded), so);
        std::thread stopper([&] {
            int sig = 0;
            sigwait(&stopSignals, &sig);
            server.stop();
        });
        const bool ok = server.run();
        if (!ok) {
            std::fprintf(stderr, "exrdeepview: cannot listen on %s port %d\n", bind.c_str(), port);
            pthread_kill(stopper.native_handle(), SIGTERM);
            stopper.join();
            return 1;
        }
        // run() returned: stopped by a signal (the stopper has finished).
        stopper.join();
        std::fprintf(stderr, "exrdeepview: stopped\n");
        return 0;
    });
}
