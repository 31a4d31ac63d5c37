// The bash scripts a farm job runs, written into OUT/scripts: tile.sh renders one tile (a Slurm
// array task, or a local task), merge.sh checks a frame's tiles and merges them. Slurm and
// --local run these same scripts, so both produce the same files.
#pragma once

#include "farm_plan.h"

#include <string>
#include <vector>

namespace deepfarm {

/// What runs after the tiles: the tools' folder, deeprender's extra arguments, and the optional
/// finishing steps of each frame.
struct Pipeline {
    std::string binDir;
    std::vector<std::string> renderArgs; ///< passed to every deeprender call, after our own
    std::string collapse;                ///< exrdeepcollapse --preset, "" = no collapse
    std::string flatten;                 ///< flat output extension (png, exr, tif, jpg), "" = none
};

/// `s` quoted for bash (single quotes; a quote inside becomes '\'').
std::string shellQuote(const std::string& s);

/// `text` with every `key` replaced by `value`.
std::string substitute(std::string text, const std::string& key, const std::string& value);

/// Writes `text` to `path` (mode 0755 when `executable`); a failure throws deep::Error naming it.
void writeFile(const std::string& path, const std::string& text, bool executable);

/// tasks.tsv: line T + 1 describes task T, "LABEL<TAB>TILE<TAB>CROP<TAB>SCENE".
std::string tasksTable(const Plan& plan);

/// tile.sh: `tile.sh OFFSET` as a Slurm array task, `tile.sh TASK THREADS` locally, and
/// `tile.sh --list FILE OFFSET` as a resumed array task (the task number on line OFFSET +
/// SLURM_ARRAY_TASK_ID + 1 of FILE). It renders
/// task T (line T + 1 of tasks.tsv) with deeprender --crop, then the pipeline's render arguments,
/// each quoted; stderr to logs/frame.F.TILE.log, "STATUS START END HOST" to
/// status/frame.F.TILE.rc. The output folder and the tools' folder are quoted into the script.
std::string tileScript(const Plan& plan, const Pipeline& pipe);

/// merge.sh: `merge.sh LABEL [THREADS]`. Fails (status 1) naming each tile of the frame without
/// status 0 and the last line of its log; otherwise runs exrdeepmerge into frame.LABEL.exr, then
/// exrdeepcollapse and exrdeepflatten when the pipeline asks for them.
std::string mergeScript(const Plan& plan, const Pipeline& pipe);

/// Writes tasks.tsv and the two scripts into the plan's folder (scripts/, and the empty tiles/,
/// logs/ and status/ the scripts write into).
void writeJobFiles(const Plan& plan, const Pipeline& pipe);

/// Throws deep::Error naming the first tool the pipeline needs (deeprender, exrdeepmerge, and
/// exrdeepcollapse or exrdeepflatten when asked for) that is not an executable in its binDir.
void checkTools(const Pipeline& pipe);

/// Throws deep::Error for a deeprender argument deepfarm sets itself (-o, --output, --crop,
/// --threads, --force, --resolution; also as --OPTION=VALUE).
void checkRenderArgs(const std::vector<std::string>& args);

} // namespace deepfarm
