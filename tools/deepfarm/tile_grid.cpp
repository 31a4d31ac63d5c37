#include "tile_grid.h"

#include <deep/error.h>

#include <cstdio>

namespace deepfarm {

std::string Tile::crop() const {
    return std::to_string(x0) + "," + std::to_string(y0) + "," + std::to_string(x1) + "," +
           std::to_string(y1);
}

void parseTileGrid(const std::string& s, int& columns, int& rows) {
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &columns, &x, &rows, &extra) != 3 || x != 'x' ||
        columns < 1 || rows < 1 || columns > 256 || rows > 256)
        throw deep::Error("--tiles: expected COLUMNSxROWS (1 to 256 each), got \"" + s + "\"");
}

std::vector<Tile> splitFrame(int width, int height, int columns, int rows) {
    if (columns > width || rows > height)
        throw deep::Error("--tiles: a " + std::to_string(columns) + "x" + std::to_string(rows) +
                          " grid does not fit a " + std::to_string(width) + "x" +
                          std::to_string(height) + " frame");
    std::vector<Tile> tiles;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < columns; ++c) {
            Tile t;
            t.name = "r" + std::to_string(r) + "c" + std::to_string(c);
            t.x0 = int(long(c) * width / columns);
            t.x1 = int(long(c + 1) * width / columns) - 1;
            t.y0 = int(long(r) * height / rows);
            t.y1 = int(long(r + 1) * height / rows) - 1;
            tiles.push_back(t);
        }
    return tiles;
}

} // namespace deepfarm
