#include "reyes_tiles.h"

#include "camera_rays.h"

namespace render {
namespace {

// The media segments of every camera sample of the tile, cut where its ray crosses surfaces.
void addTileMedia(const Frame& frame, const deep::Box2i& tile, ReyesTileScratch& sc) {
    const int rays = frame.pattern.raysPerPixel();
    const CameraSample* samples = sc.cameraSamples.data();
    for (int y = tile.min.y; y <= tile.max.y; ++y)
        for (int x = tile.min.x; x <= tile.max.x; ++x, samples += rays) {
            traceCameraRays(frame, samples, sc.hits, nullptr);
            sc.media.integrate(frame, samples, sc.hits);
            for (int r = 0; r < rays; ++r)
                sc.samples.addVolume(
                    {x, y, samples[r].mask},
                    sc.media.deepSegments(frame.scene, r, sc.hits[std::size_t(r)]));
        }
}

} // namespace

void renderReyesTile(const Frame& frame, const Tile& tile, ReyesTileScratch& sc,
                     deep::CollapsedTile& out) {
    sc.samples.start(frame.scene, frame.layout, frame.options, tile.pixels);
    tileCameraSamples(frame, tile.pixels, sc.cameraSamples);
    sc.dice.hitValues.resize(std::size_t(frame.layout.valueCount));
    MicropolygonTile mt;
    mt.column = tile.column, mt.row = tile.row;
    mt.pixels = tile.pixels;
    mt.samples = sc.cameraSamples.data();
    mt.raysPerPixel = frame.pattern.raysPerPixel();
    VertexShading shading;
    shading.shader = &*frame.shader;
    shading.specularWidening = frame.options.specularWidening;
    shading.specularFilter = frame.options.specularFilter;
    if (frame.hbao) shading.aoBuffer = &frame.hbao->buffer, shading.hbao = &frame.hbao->ao;
    frame.micropolygons->renderTile(mt, shading, sc.dice, sc.samples);
    if (frame.volumes) addTileMedia(frame, tile.pixels, sc);
    sc.samples.collapse(out);
}

} // namespace render
