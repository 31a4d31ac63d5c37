// How a frame splits into tiles: a grid of columns x rows whose tiles cover every pixel exactly
// once, each named by its row and column ("r0c1").
#pragma once

#include <string>
#include <vector>

namespace deepfarm {

/// One tile of a frame: inclusive pixel corners, named by its row and column ("r0c1").
struct Tile {
    std::string name;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    int task = 0; ///< index into tasks.tsv (and the Slurm array, minus the array's offset)
    /// A tile submitted again by `deepfarm resume`: its own array job and index ("" and -1 while
    /// it is still the frame's first submission).
    std::string arrayJob;
    int arrayIndex = -1;
    /// "X0,Y0,X1,Y1", as deeprender --crop takes it.
    std::string crop() const;
};

/// "CxR" (columns x rows), both 1..256; anything else throws deep::Error naming --tiles.
void parseTileGrid(const std::string& s, int& columns, int& rows);

/// Tiles of a WxH frame in a columns x rows grid, row by row from the top (as EXR's y): column i
/// spans [floor(i W / columns), floor((i + 1) W / columns) - 1], rows likewise, so every pixel is
/// in exactly one tile and tiles differ by at most a pixel. A grid with more columns than W (or
/// rows than H) throws. Tasks are left 0.
std::vector<Tile> splitFrame(int width, int height, int columns, int rows);

} // namespace deepfarm
