#include "server.h"

#include "pixel_dump.h"
#include "png_encode.h"
#include "subpixel_curve.h"
#include "views.h"

#include <deep/crop.h>
#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/pixel_filter.h>

#include <httplib.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <list>
#include <map>
#include <mutex>
#include <random>
#include <sstream>

namespace exrdeepview {

using Json = deeptools::PixelJson;

namespace {

constexpr std::size_t kMaxTarget = 2048;
constexpr std::size_t kMaxBody = 1024;
constexpr int kWorkers = 4;
constexpr std::size_t kCacheEntries = 8;

// A request the client got wrong: its status and a one-line reason.
struct HttpError {
    int status;
    std::string message;
};

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return {};
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

bool sameToken(const std::string& a, const std::string& b) {
    if (a.size() != b.size()) return false;
    unsigned char d = 0;
    for (std::size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
    return d == 0;
}

void sendError(httplib::Response& res, int status, const std::string& message) {
    res.status = status;
    res.set_content(Json({{"error", message}}).dump() + "\n", "application/json");
}

double number(const httplib::Request& req, const char* key, double fallback) {
    if (!req.has_param(key)) return fallback;
    const std::string v = req.get_param_value(key);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || *end || !std::isfinite(d))
        throw HttpError{400, std::string("parameter ") + key + ": not a number"};
    return d;
}

int integer(const httplib::Request& req, const char* key) {
    if (!req.has_param(key)) throw HttpError{400, std::string("parameter ") + key + " is missing"};
    const double d = number(req, key, 0);
    if (d != std::floor(d) || std::fabs(d) > 1e9)
        throw HttpError{400, std::string("parameter ") + key + ": not an integer"};
    return int(d);
}

bool flag(const httplib::Request& req, const char* key) {
    return req.has_param(key) && req.get_param_value(key) == "1";
}

// The depth slice [near, far] asked for, or none.
struct Slice {
    bool on = false;
    float near = 0, far = 0;
    std::string key() const { return on ? std::to_string(near) + ":" + std::to_string(far) : "-"; }
};

Slice slice(const httplib::Request& req) {
    Slice s;
    if (!req.has_param("near") && !req.has_param("far")) return s;
    s.on = true;
    s.near = float(number(req, "near", -HUGE_VAL));
    s.far = float(number(req, "far", HUGE_VAL));
    if (s.near > s.far) throw HttpError{400, "near is beyond far"};
    return s;
}

// A small least-recently-used cache.
template <class T>
class Cache {
public:
    template <class Make>
    std::shared_ptr<const T> get(const std::string& key, Make&& make) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            for (auto it = entries_.begin(); it != entries_.end(); ++it)
                if (it->first == key) {
                    entries_.splice(entries_.begin(), entries_, it);
                    return it->second;
                }
        }
        auto value = std::make_shared<const T>(make());
        std::lock_guard<std::mutex> lock(mutex_);
        entries_.emplace_front(key, value);
        if (entries_.size() > kCacheEntries) entries_.pop_back();
        return value;
    }

private:
    std::mutex mutex_;
    std::list<std::pair<std::string, std::shared_ptr<const T>>> entries_;
};

Json box(const deep::Box2i& b) {
    return {{"min", {b.min.x, b.min.y}}, {"max", {b.max.x, b.max.y}}};
}

} // namespace

std::string randomToken() {
    std::random_device rd; // /dev/urandom on Linux
    std::string t;
    static const char* hex = "0123456789abcdef";
    for (int i = 0; i < 4; ++i) {
        std::uint32_t v = rd();
        for (int k = 0; k < 8; ++k, v >>= 4) t += hex[v & 15];
    }
    return t;
}

struct Server::Impl {
    std::vector<LoadedFile> files;
    ServerOptions options;
    std::map<std::string, std::pair<std::string, std::string>> assets; // name -> body, type
    httplib::Server http;
    std::string host; // the Host header every request must carry
    Cache<deep::DeepImage> slices;
    Cache<deep::FlatImage> flats;

    const LoadedFile& file(const std::string& index) {
        // The route's pattern admits digits only; the index is never a path.
        if (index.size() > 6 || std::stoul(index) >= files.size())
            throw HttpError{404, "no file " + index};
        const LoadedFile& f = files[std::stoul(index)];
        if (!f.image) throw HttpError{422, f.name + ": " + f.error};
        return f;
    }

    std::shared_ptr<const deep::DeepImage> sliced(const LoadedFile& f, const Slice& s) {
        if (!s.on) return f.image;
        return slices.get(f.path + "|" + s.key(), [&] {
            return deep::cropDepth(*f.image, s.near, s.far, {false, options.threads});
        });
    }

    std::shared_ptr<const deep::FlatImage> flat(const LoadedFile& f, const httplib::Request& req) {
        const Slice s = slice(req);
        const std::string filter = req.has_param("filter") ? req.get_param_value("filter") : "box";
        deep::FlattenOptions fo;
        try {
            fo.filter = deep::parsePixelFilter(filter);
        } catch (const deep::Error& e) {
            throw HttpError{400, e.what()};
        }
        fo.legacy = flag(req, "legacy");
        fo.threads = options.threads;
        const std::string key =
            f.path + "|" + filter + "|" + (fo.legacy ? "L" : "M") + "|" + s.key();
        return flats.get(key, [&] { return deep::flatten(*sliced(f, s), fo); });
    }

    // The pixel's samples alone (and cut to the slice): cheap for any image size.
    deep::DeepImage pixelImage(const LoadedFile& f, int x, int y, const Slice& s) {
        if (!f.image->contains(x, y))
            throw HttpError{400, "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                     ") is outside the data window"};
        deep::DeepImage one = deep::cropBox(*f.image, deep::Box2i({x, y}, {x, y}), {1, {}});
        return s.on ? deep::cropDepth(one, s.near, s.far, {false, 1}) : one;
    }

    static void png(httplib::Response& res, const Rgb8& img) {
        res.set_header("X-Map-Max", std::to_string(img.max));
        res.set_content(encodePng(img.pixels, img.width, img.height, 3), "image/png");
    }

    Json fileList() const {
        Json list = Json::array();
        for (std::size_t i = 0; i < files.size(); ++i) {
            const LoadedFile& f = files[i];
            Json j = {{"index", i}, {"name", f.name}};
            if (!f.image) {
                j["error"] = f.error;
            } else {
                const deep::DeepImage& im = *f.image;
                Json chans = Json::array();
                bool ids = false;
                for (const auto& c : im.channels()) {
                    chans.push_back(c.name);
                    ids = ids || c.role == deep::ChannelRole::Id;
                }
                std::uint32_t most = 0;
                for (std::size_t p = 0; p < im.pixelCount(); ++p)
                    most = std::max(most, im.sampleCount(p));
                float zlo = HUGE_VALF, zhi = -HUGE_VALF;
                for (std::size_t k = 0; k < im.sampleCount(); ++k) {
                    if (std::isfinite(im.zFront()[k])) zlo = std::min(zlo, im.zFront()[k]);
                    if (std::isfinite(im.zBack()[k])) zhi = std::max(zhi, im.zBack()[k]);
                }
                j.update({{"data_window", box(im.dataWindow())},
                          {"display_window", box(im.displayWindow())},
                          {"channels", chans},
                          {"has_ids", ids},
                          {"has_masks", im.hasMasks()},
                          {"samples", im.sampleCount()},
                          {"max_samples_per_pixel", most},
                          {"depth_range",
                           {zlo <= zhi ? Json(zlo) : Json(), zlo <= zhi ? Json(zhi) : Json()}},
                          {"open_ms", f.openMs}});
            }
            list.push_back(j);
        }
        return list;
    }

    // Samples of the pixels within `radius` of (x, y) as points for the 3D view: x, y, Z, ZBack,
    // r, g, b, alpha, flags, id each.
    Json points(const LoadedFile& f, int x, int y, int radius, const Slice& s) {
        const deep::DeepImage& im = *f.image;
        const deep::Box2i& dw = im.dataWindow();
        const deep::Box2i b({std::max(dw.min.x, x - radius), std::max(dw.min.y, y - radius)},
                            {std::min(dw.max.x, x + radius), std::min(dw.max.y, y + radius)});
        if (b.isEmpty()) throw HttpError{400, "region outside the data window"};
        deep::DeepImage crop = deep::cropBox(im, b, {options.threads, {}});
        if (s.on) crop = deep::cropDepth(crop, s.near, s.far, {false, options.threads});
        const int cr = crop.findChannel("R"), cg = crop.findChannel("G"),
                  cb = crop.findChannel("B"), ca = crop.findChannel("A");
        int cid = -1;
        for (int c = 0; c < crop.channelCount() && cid < 0; ++c)
            if (crop.channels()[std::size_t(c)].role == deep::ChannelRole::Id) cid = c;
        Json pts = Json::array();
        constexpr std::size_t kMaxPoints = 200000;
        for (int py = b.min.y; py <= b.max.y; ++py)
            for (int px = b.min.x; px <= b.max.x; ++px) {
                const deep::SampleRange r = crop.samples(px, py);
                for (std::size_t i = r.begin; i < r.end() && pts.size() < kMaxPoints; ++i) {
                    auto v = [&](int c) { return c < 0 ? 0.0f : crop.channelData(c)[i]; };
                    pts.push_back({px, py, crop.zFront()[i], crop.zBack()[i], v(cr), v(cg), v(cb),
                                   ca < 0 ? 1.0f : v(ca), crop.flags()[i],
                                   cid < 0 ? 0u : crop.uintData(cid)[i]});
                }
            }
        return {{"box", box(b)}, {"points", pts}, {"truncated", pts.size() >= kMaxPoints}};
    }

    template <class F>
    httplib::Server::Handler guarded(F&& body) {
        return [body](const httplib::Request& req, httplib::Response& res) {
            try {
                body(req, res);
            } catch (const HttpError& e) {
                sendError(res, e.status, e.message);
            } catch (const std::exception& e) {
                sendError(res, 500, e.what());
            }
        };
    }

    void routes() {
        const std::string t = "/" + options.token;
        for (const auto& [name, asset] : assets) {
            const auto body = asset;
            auto serve = [body](const httplib::Request&, httplib::Response& res) {
                res.set_content(body.first, body.second.c_str());
            };
            http.Get(t + "/" + name, serve);
            if (name == "index.html") http.Get(t + "/", serve);
        }
        http.Get(t + "/api/files", guarded([this](const httplib::Request&, httplib::Response& res) {
                     res.set_content(fileList().dump(), "application/json");
                 }));
        http.Get(t + R"(/api/file/(\d+)/image\.png)",
                 guarded([this](const httplib::Request& req, httplib::Response& res) {
                     const LoadedFile& f = file(req.matches[1]);
                     const std::string view =
                         req.has_param("view") ? req.get_param_value("view") : "flat";
                     if (view == "flat") {
                         png(res, colorView(*flat(f, req), float(number(req, "exposure", 0))));
                         return;
                     }
                     try {
                         png(res, mapView(*sliced(f, slice(req)), view));
                     } catch (const deep::Error& e) {
                         throw HttpError{400, e.what()};
                     }
                 }));
        http.Get(t + R"(/api/diff\.png)",
                 guarded([this](const httplib::Request& req, httplib::Response& res) {
                     const LoadedFile& a = file(req.has_param("a") ? req.get_param_value("a") : "");
                     const LoadedFile& b = file(req.has_param("b") ? req.get_param_value("b") : "");
                     png(res, differenceView(*flat(a, req), *flat(b, req)));
                 }));
        http.Get(t + R"(/api/file/(\d+)/pixel)",
                 guarded([this](const httplib::Request& req, httplib::Response& res) {
                     const LoadedFile& f = file(req.matches[1]);
                     const int x = integer(req, "x"), y = integer(req, "y");
                     const deep::DeepImage one = pixelImage(f, x, y, slice(req));
                     Json d = deeptools::pixelDump(one, x, y, 1);
                     d["data_window"] = box(f.image->dataWindow());
                     res.set_content(d.dump(), "application/json");
                 }));
        http.Get(t + R"(/api/file/(\d+)/subpixel)",
                 guarded([this](const httplib::Request& req, httplib::Response& res) {
                     const LoadedFile& f = file(req.matches[1]);
                     const int x = integer(req, "x"), y = integer(req, "y");
                     const int sx = integer(req, "sx"), sy = integer(req, "sy");
                     if (sx < 0 || sx > 7 || sy < 0 || sy > 7)
                         throw HttpError{400, "subpixel outside 0..7"};
                     const deep::DeepImage one = pixelImage(f, x, y, slice(req));
                     res.set_content(subpixelCurve(one, x, y, sx, sy).dump(), "application/json");
                 }));
        http.Get(t + R"(/api/file/(\d+)/points)",
                 guarded([this](const httplib::Request& req, httplib::Response& res) {
                     const LoadedFile& f = file(req.matches[1]);
                     const int radius = integer(req, "radius");
                     if (radius < 0 || radius > 64) throw HttpError{400, "radius outside 0..64"};
                     res.set_content(
                         points(f, integer(req, "x"), integer(req, "y"), radius, slice(req)).dump(),
                         "application/json");
                 }));
    }

    // The safety rules, before any route is looked at.
    httplib::Server::HandlerResponse screen(const httplib::Request& req, httplib::Response& res) {
        if (req.method != "GET" && req.method != "HEAD") {
            sendError(res, 405, "read-only: GET only");
            return httplib::Server::HandlerResponse::Handled;
        }
        const std::string length = req.get_header_value("Content-Length");
        if (req.target.size() > kMaxTarget || req.body.size() > kMaxBody ||
            (!length.empty() &&
             (length.size() > 6 || length.find_first_not_of("0123456789") != std::string::npos ||
              std::stoul(length) > kMaxBody))) {
            sendError(res, 413, "request too large");
            return httplib::Server::HandlerResponse::Handled;
        }
        if (req.get_header_value_count("Host") != 1 || req.get_header_value("Host") != host) {
            sendError(res, 421, "wrong Host header: expected " + host);
            return httplib::Server::HandlerResponse::Handled;
        }
        const std::string prefix = "/" + options.token;
        const std::string head = req.path.substr(0, prefix.size());
        if (!sameToken(head, prefix) ||
            (req.path.size() > prefix.size() && req.path[prefix.size()] != '/')) {
            sendError(res, 403, "missing or wrong token");
            return httplib::Server::HandlerResponse::Handled;
        }
        return httplib::Server::HandlerResponse::Unhandled;
    }
};

Server::Server(std::vector<LoadedFile> files, ServerOptions options) : impl_(new Impl) {
    impl_->files = std::move(files);
    impl_->options = std::move(options);
    if (impl_->options.token.empty()) impl_->options.token = randomToken();
    for (const auto& [name, type] : std::vector<std::pair<std::string, std::string>>{
             {"index.html", "text/html; charset=utf-8"},
             {"app.js", "text/javascript; charset=utf-8"},
             {"style.css", "text/css; charset=utf-8"}}) {
        std::string body = readFile(impl_->options.pageDir + "/" + name);
        if (body.empty())
            throw deep::Error(impl_->options.pageDir + "/" + name + ": cannot read the page");
        impl_->assets[name] = {std::move(body), type};
    }
    if (!impl_->options.threeJs.empty()) {
        std::string body = readFile(impl_->options.threeJs);
        if (!body.empty()) impl_->assets["three.min.js"] = {std::move(body), "text/javascript"};
    }
}

Server::~Server() = default;

bool Server::run() {
    Impl& s = *impl_;
    s.http.new_task_queue = [] { return new httplib::ThreadPool(kWorkers); };
    s.http.set_payload_max_length(kMaxBody);
    s.http.set_tcp_nodelay(true); // else small replies wait 40 ms for a delayed ACK
    s.http.set_read_timeout(5, 0);
    s.http.set_write_timeout(10, 0);
    s.http.set_keep_alive_max_count(100);
    s.http.set_default_headers(
        {{"Cache-Control", "no-store"},
         {"X-Content-Type-Options", "nosniff"},
         {"Referrer-Policy", "no-referrer"},
         {"Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; "
                                     "style-src 'self'; connect-src 'self'"}});
    s.http.set_pre_routing_handler(
        [&s](const httplib::Request& req, httplib::Response& res) { return s.screen(req, res); });
    s.http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
        if (res.body.empty()) sendError(res, res.status, res.status == 404 ? "not found" : "error");
    });
    s.http.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                                    std::exception_ptr) { sendError(res, 500, "internal error"); });
    s.routes();
    int port = s.options.port;
    if (port == 0) {
        port = s.http.bind_to_any_port(s.options.bind);
        if (port < 0) return false;
    } else if (!s.http.bind_to_port(s.options.bind, port)) {
        return false;
    }
    const bool v6 = s.options.bind.find(':') != std::string::npos;
    s.host = (v6 ? "[" + s.options.bind + "]" : s.options.bind) + ":" + std::to_string(port);
    std::printf("http://%s/%s/\n", s.host.c_str(), s.options.token.c_str());
    std::fflush(stdout);
    return s.http.listen_after_bind();
}

void Server::stop() {
    impl_->http.stop();
}

} // namespace exrdeepview
