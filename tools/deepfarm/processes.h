// Child processes for deepfarm: run a command and capture what it prints (sbatch, squeue), and
// start commands with their output sent to a file (the local runner's tasks).
#pragma once

#include <string>
#include <sys/types.h>
#include <vector>

namespace deepfarm {

struct Captured {
    int status = -1; ///< exit status; 128 + N when killed by signal N; -1 when it could not start
    std::string out, err;
};

/// The exit status of a waitpid() status word, the shell's way (128 + N for signal N).
int exitStatus(int wstatus);

/// Runs args[0] (found on PATH) with stdin from /dev/null and waits; returns its stdout, stderr and
/// exit status. A program that cannot be started gives status -1 and the reason in `err`.
Captured capture(const std::vector<std::string>& args);

/// Starts args[0] (an absolute path or found on PATH) with stdin from /dev/null and stdout and
/// stderr appended to `logFile`; returns its pid (the caller waits for it). Throws when it cannot
/// start.
pid_t startLogged(const std::vector<std::string>& args, const std::string& logFile);

/// The first line of `text` that is not blank, leading blanks dropped, without its newline (for
/// one-line error messages); "" when there is none.
std::string firstLine(const std::string& text);

} // namespace deepfarm
