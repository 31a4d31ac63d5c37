// exrdeepview's HTTP layer: the safety rules, the routes, and the caches of flattened images.
//
// Every request must name the bound address in its Host header (421 otherwise, against DNS
// rebinding) and start its path with the random token (403 otherwise). Only GET and HEAD (405),
// request targets up to 2 KiB and bodies up to 1 KiB (413). Files are addressed by their index on
// the command line; the page's own files are read once at start-up into memory, so no part of a
// request ever reaches the filesystem. Four worker threads handle requests; any failure is a
// status with a one-line JSON error, never a crashed server.
#pragma once

#include <deep/deep_image.h>

#include <memory>
#include <string>
#include <vector>

namespace exrdeepview {

struct LoadedFile {
    std::string path;
    std::string name;                             ///< the file name without its folder
    std::shared_ptr<const deep::DeepImage> image; ///< null when it failed to load
    std::string error;                            ///< why it failed
    double openMs = 0.0;
};

struct ServerOptions {
    std::string bind = "127.0.0.1";
    int port = 0;        ///< 0: a free port chosen by the system
    int threads = 0;     ///< flatten threads (0 = all cores)
    std::string pageDir; ///< index.html, app.js, style.css
    std::string threeJs; ///< three.min.js, or empty (no 3D view)
    std::string token;   ///< empty: a random one
};

/// Serves `files` until stop() is called from another thread (or a signal handler thread).
/// Prints the URL on stdout once listening. Returns false when the address cannot be bound.
class Server {
public:
    Server(std::vector<LoadedFile> files, ServerOptions options);
    ~Server();
    bool run();
    void stop();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// 32 hex digits from the system's random source.
std::string randomToken();

} // namespace exrdeepview
