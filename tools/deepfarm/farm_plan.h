// deepfarm's plan of a job: which scene each frame renders, how a frame splits into tiles, which
// task renders which tile, and the names every output gets. The plan is saved as farm.json in the
// output folder so that `deepfarm status` (and --wait) can read it back.
#pragma once

#include "tile_grid.h"

#include <string>
#include <vector>

namespace deepfarm {

struct Frame {
    int number = 0;
    std::string label; ///< the number with at least 4 digits: output names use it
    std::string scene; ///< absolute path
    int width = 0, height = 0;
    std::vector<Tile> tiles;
    std::string arrayJob; ///< Slurm job id of the array holding this frame's tiles ("" locally)
    int arrayOffset = 0;  ///< task index of the array's index 0
    std::string mergeJob; ///< Slurm job id of the frame's merge job
    std::string compJob;  ///< Slurm array of the frame's comp task (with --comp), and its index
    int compIndex = 0;
};

/// The resources every task asks for, saved so that `deepfarm resume` asks for the same.
struct TaskResources {
    int cpusPerTask = 1;
    std::string memory = "2G", time = "01:00:00", partition, account;
    int maxRunning = 0;                  ///< array throttle (%N), 0 = none
    std::vector<std::string> sbatchArgs; ///< passed to every sbatch as they are
};

struct Plan {
    std::string out;            ///< absolute output folder
    std::string mode = "slurm"; ///< "slurm" or "local"
    int columns = 1, rows = 1;
    std::vector<Frame> frames;
    TaskResources resources;
    int resumes = 0;  ///< how many times `deepfarm resume` has submitted tasks again
    std::string comp; ///< the --comp spec (absolute), "" = none: comp.sh runs after each merge
};

/// The Slurm array job a tile's task is in, and its id "JOB_INDEX" (the frame's array unless the
/// tile was resubmitted).
std::string arrayJobOf(const Frame& f, const Tile& t);
std::string taskIdOf(const Frame& f, const Tile& t);

/// The frame number with at least 4 digits (7 -> "0007").
std::string frameLabel(int number);

// Output names, all relative to the output folder.
std::string framePath(const Frame& f);                 ///< frame.NNNN.exr
std::string tileStem(const Frame& f, const Tile& t);   ///< frame.NNNN.rRcC
std::string tilePath(const Frame& f, const Tile& t);   ///< tiles/frame.NNNN.rRcC.exr
std::string tileLog(const Frame& f, const Tile& t);    ///< logs/frame.NNNN.rRcC.log
std::string tileStatus(const Frame& f, const Tile& t); ///< status/frame.NNNN.rRcC.rc
std::string tileRun(const Frame& f, const Tile& t);    ///< status/frame.NNNN.rRcC.run (its start)
std::string mergeLog(const Frame& f);                  ///< logs/frame.NNNN.merge.log
std::string mergeStatus(const Frame& f);               ///< status/frame.NNNN.merge.rc
std::string compLog(const Frame& f);                   ///< logs/frame.NNNN.comp.log
std::string compStatus(const Frame& f);                ///< status/frame.NNNN.comp.rc

/// `path` absolute and normalised, without a trailing slash.
std::string absoluteFolder(const std::string& path);

/// "WxH" (positive) as numbers; anything else throws deep::Error naming --resolution.
void parseResolution(const std::string& s, int& w, int& h);

/// The camera resolution a scene file asks for (deeprender's default 640x360 when it names none).
/// Only this field is read here; deeprender checks the rest when the tile renders.
void sceneResolution(const std::string& scene, int& w, int& h);

/// What a submission asks for, as the command line gives it.
struct PlanRequest {
    std::vector<std::string> scenes; ///< scene files, one a frame, or one printf pattern
    std::string frames;              ///< --frames FIRST-LAST or FRAME, "" = none
    std::string tiles = "2x2";       ///< --tiles COLUMNSxROWS
    std::string resolution;          ///< --resolution WxH, "" = each scene's own
    std::string out;                 ///< the output folder as given
    bool local = false;
};

/// The plan of a request: frames from a pattern over --frames, or from a list of scene files
/// numbered from --frames' first frame (default 1); every scene must exist. Tasks are numbered
/// tile by tile, frame after frame, from 0. Bad input throws deep::Error with a one-line reason.
Plan makePlan(const PlanRequest& request);

/// The text of farm.json for `plan`.
std::string planJson(const Plan& plan);

/// Reads OUT/farm.json back, with `out` set to where the folder is now; a missing or damaged file
/// is a one-line error naming it.
Plan readPlan(const std::string& outDir);

} // namespace deepfarm
