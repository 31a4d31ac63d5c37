#include <deep/error.h>

#include <cstdio>
#include <mutex>

namespace deep {
namespace {

std::mutex& logMutex() {
    static std::mutex m;
    return m;
}

LogHandler& handler() {
    static LogHandler h = [](const std::string& message) {
        std::fprintf(stderr, "warning: %s\n", message.c_str());
    };
    return h;
}

} // namespace

void setLogHandler(LogHandler h) {
    std::lock_guard<std::mutex> lock(logMutex());
    handler() = std::move(h);
}

void logWarning(const std::string& message) {
    std::lock_guard<std::mutex> lock(logMutex());
    if (handler()) handler()(message);
}

} // namespace deep
