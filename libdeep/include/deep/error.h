// The one exception type the library throws, and its logging hook.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace deep {

/// Every failure the library reports: a bad file, a resource limit, a bad argument. what() is one
/// line, already naming the file (and part) where one is involved: "shot.exr: part 1: reason".
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// Thrown by an operation whose progress callback (run_options.h) returned false.
class Cancelled : public Error {
public:
    explicit Cancelled(const std::string& operation) : Error(operation + ": cancelled") {}
};

/// Warnings (sanitised values, ignored channels) go to one handler; the default prints them to
/// stderr prefixed with "warning: ". Pass an empty function to silence them. Thread-safe.
using LogHandler = std::function<void(const std::string& message)>;
void setLogHandler(LogHandler handler);
void logWarning(const std::string& message);

} // namespace deep
