#include "job_scripts.h"

#include <deep/error.h>

#include <filesystem>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace deepfarm {

namespace fs = std::filesystem;

namespace {

// Both scripts record "STATUS START END HOST" (epoch seconds) in a status file, renamed into place
// so a reader never sees half of one. @FARM@, @BIN@, @RENDER_ARGS@ and @FINISHING@ are filled in.
const char* const kTileScript = R"SH(#!/bin/bash
# Written by deepfarm: renders one tile of one frame with deeprender --crop.
#   Slurm array task:  tile.sh OFFSET          (the task is OFFSET + SLURM_ARRAY_TASK_ID)
#   local:             tile.sh TASK THREADS
#   resumed array task: tile.sh --list FILE OFFSET  (the task on line OFFSET + SLURM_ARRAY_TASK_ID + 1
#                       of FILE)
# Task T is line T + 1 of tasks.tsv. deeprender's stderr goes to logs/frame.F.TILE.log and the
# exit status to status/frame.F.TILE.rc ("STATUS START END HOST RESTARTS").
set -u
farm=@FARM@
bin=@BIN@
if [ "$1" = --list ]; then
  task=$(sed -n "$(( $3 + ${SLURM_ARRAY_TASK_ID:?not a Slurm array task} + 1 ))p" "$2")
  threads=${SLURM_CPUS_PER_TASK:-1}
  if [ -z "$task" ]; then echo "deepfarm: no task $(( $3 + SLURM_ARRAY_TASK_ID )) in $2" >&2; exit 2; fi
elif [ $# -ge 2 ]; then task=$1 threads=$2
else task=$(( $1 + ${SLURM_ARRAY_TASK_ID:?not a Slurm array task} )) threads=${SLURM_CPUS_PER_TASK:-1}
fi
IFS=$'\t' read -r frame tile crop scene <<< "$(sed -n "$((task + 1))p" "$farm/tasks.tsv")"
if [ -z "${scene:-}" ]; then echo "deepfarm: task $task is not in $farm/tasks.tsv" >&2; exit 2; fi
name=frame.$frame.$tile
start=$(date +%s.%N)
restarts=${SLURM_RESTART_COUNT:-0}
finish() {  # finish STATUS FILE
  echo "$1 $start $(date +%s.%N) $(hostname -s) $restarts" > "$2.tmp.$$" && mv -f "$2.tmp.$$" "$2"
  exit "$1"
}
# Idempotent: the tile is done only once its status file says 0. deeprender writes a temporary
# file beside the tile and renames it on success; one left by a killed task is removed here.
# status/NAME.run records the start (a task Slurm requeued starts again, SLURM_RESTART_COUNT up).
rm -f "$farm/status/$name.rc" "$farm/tiles/.$name.tmp"*
echo "$start $(hostname -s) $restarts ${SLURM_JOB_ID:-local}" > "$farm/status/$name.run.tmp.$$" &&
  mv -f "$farm/status/$name.run.tmp.$$" "$farm/status/$name.run"
"$bin/deeprender" "$scene" -o "$farm/tiles/$name.exr" --crop "$crop" --threads "$threads" \
  --quiet --force@RENDER_ARGS@ 2> "$farm/logs/$name.log"
finish $? "$farm/status/$name.rc"
)SH";

const char* const kMergeScript = R"SH(#!/bin/bash
# Written by deepfarm: finishes one frame once its tile tasks have ended (Slurm runs it with
# --dependency=afterany on them, so it also runs when a tile failed, and then fails itself).
#   merge.sh LABEL [THREADS]
# Every tile must have status 0; otherwise each failed tile is named, with the last line of its
# log, in logs/frame.LABEL.merge.log and the job exits 1. Then exrdeepmerge joins the tiles into
# frame.LABEL.exr and the optional steps follow. Status in status/frame.LABEL.merge.rc.
set -u
farm=@FARM@
bin=@BIN@
frame=$1
threads=${2:-${SLURM_CPUS_PER_TASK:-1}}
name=frame.$frame
status=$farm/status/$name.merge.rc
start=$(date +%s.%N)
finish() {  # finish STATUS FILE
  echo "$1 $start $(date +%s.%N) $(hostname -s)" > "$2.tmp.$$" && mv -f "$2.tmp.$$" "$2"
  exit "$1"
}
rm -f "$status" "$farm/.$name."*tmp*  # and the temporary outputs of a merge that was killed
exec 2> "$farm/logs/$name.merge.log"
tiles=() bad=0
while IFS=$'\t' read -r f tile crop scene; do
  [ "$f" = "$frame" ] || continue
  rcfile=$farm/status/$name.$tile.rc log=$farm/logs/$name.$tile.log
  if [ ! -s "$rcfile" ]; then
    echo "deepfarm: frame $frame: tile $tile (crop $crop) ended without a status (cancelled, out of time or lost): $log" >&2
    bad=1; continue
  fi
  read -r rc rest < "$rcfile"
  if [ "$rc" != 0 ]; then
    why=$(grep -v '^[[:space:]]*$' "$log" 2> /dev/null | tail -n 1)
    echo "deepfarm: frame $frame: tile $tile (crop $crop) failed with status $rc: ${why:-no message}" >&2
    bad=1; continue
  fi
  tiles+=("$farm/tiles/$name.$tile.exr")
done < "$farm/tasks.tsv"
[ "$bad" = 0 ] || finish 1 "$status"
if [ "${#tiles[@]}" = 0 ]; then echo "deepfarm: frame $frame is not in $farm/tasks.tsv" >&2; finish 2 "$status"; fi
"$bin/exrdeepmerge" "${tiles[@]}" -o "$farm/$name.exr" --threads "$threads" --force || finish $? "$status"
@FINISHING@finish 0 "$status"
)SH";

} // namespace

std::string shellQuote(const std::string& s) {
    std::string out = "'";
    for (char c : s) {
        if (c == '\'')
            out += "'\\''";
        else
            out += c;
    }
    return out + "'";
}

std::string substitute(std::string text, const std::string& key, const std::string& value) {
    for (std::size_t at = text.find(key); at != std::string::npos;
         at = text.find(key, at + value.size()))
        text.replace(at, key.size(), value);
    return text;
}

void writeFile(const std::string& path, const std::string& text, bool executable) {
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out << text;
        if (!out.flush()) throw deep::Error(path + ": cannot write it");
    }
    if (executable && ::chmod(path.c_str(), 0755) != 0)
        throw deep::Error(path + ": cannot make it executable");
}

std::string tasksTable(const Plan& plan) {
    std::string text;
    for (const Frame& f : plan.frames)
        for (const Tile& t : f.tiles)
            text += f.label + "\t" + t.name + "\t" + t.crop() + "\t" + f.scene + "\n";
    return text;
}

std::string tileScript(const Plan& plan, const Pipeline& pipe) {
    std::string extra;
    for (const std::string& a : pipe.renderArgs) extra += " " + shellQuote(a);
    std::string s = substitute(kTileScript, "@RENDER_ARGS@", extra);
    s = substitute(s, "@FARM@", shellQuote(plan.out));
    return substitute(s, "@BIN@", shellQuote(pipe.binDir));
}

std::string mergeScript(const Plan& plan, const Pipeline& pipe) {
    std::string finishing, deep = "$farm/$name.exr";
    const std::string onError = " || finish $? \"$status\"\n";
    if (!pipe.collapse.empty()) {
        finishing += "\"$bin/exrdeepcollapse\" \"" + deep +
                     "\" -o \"$farm/$name.collapsed.exr\" --preset " + shellQuote(pipe.collapse) +
                     " --threads \"$threads\" --force >&2" + onError;
        deep = "$farm/$name.collapsed.exr";
    }
    if (!pipe.flatten.empty())
        finishing += "\"$bin/exrdeepflatten\" \"" + deep + "\" -o \"$farm/$name." + pipe.flatten +
                     "\" --threads \"$threads\" --force" + onError;
    std::string s = substitute(kMergeScript, "@FINISHING@", finishing);
    s = substitute(s, "@FARM@", shellQuote(plan.out));
    return substitute(s, "@BIN@", shellQuote(pipe.binDir));
}

void writeJobFiles(const Plan& plan, const Pipeline& pipe) {
    for (const char* dir : {"scripts", "tiles", "logs", "status"}) {
        std::error_code ec;
        fs::create_directories(fs::path(plan.out) / dir, ec);
        if (ec) throw deep::Error(plan.out + "/" + dir + ": cannot create it: " + ec.message());
    }
    writeFile(plan.out + "/tasks.tsv", tasksTable(plan), false);
    writeFile(plan.out + "/scripts/tile.sh", tileScript(plan, pipe), true);
    writeFile(plan.out + "/scripts/merge.sh", mergeScript(plan, pipe), true);
}

void checkTools(const Pipeline& pipe) {
    std::vector<std::string> tools = {"deeprender", "exrdeepmerge"};
    if (!pipe.collapse.empty()) tools.push_back("exrdeepcollapse");
    if (!pipe.flatten.empty()) tools.push_back("exrdeepflatten");
    for (const std::string& t : tools) {
        const std::string path = pipe.binDir + "/" + t;
        if (::access(path.c_str(), X_OK) != 0)
            throw deep::Error(path +
                              ": not found (--bin-dir names the folder of the toolkit's tools)");
    }
}

void checkRenderArgs(const std::vector<std::string>& args) {
    for (const std::string& a : args)
        for (const char* own : {"-o", "--output", "--crop", "--threads", "--force", "--resolution"})
            if (a == own || a.rfind(std::string(own) + "=", 0) == 0)
                throw deep::Error("--render-args: " + a + " is set by deepfarm itself");
}

} // namespace deepfarm
