#include "render.h"

#include "flat_tiles.h"
#include "frame.h"
#include "ray_tiles.h"
#include "reyes_tiles.h"

#include <deep/error.h>
#include <deep/merge.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>

namespace render {

deep::CollapseOptions RenderOptions::defaultCollapse() {
    deep::CollapseOptions o = deep::CollapseOptions::recommended();
    o.byId = true;
    // No sample limit: it merges hidden surfaces across depth gaps (a box's front and back faces),
    // which is free for this element alone but wrong once another element is merged in between.
    o.maxSamples = 0;
    return o;
}

deep::CollapseOptions RenderOptions::exactCollapse() {
    deep::CollapseOptions o = deep::CollapseOptions::exact();
    o.byId = true;
    return o;
}

deep::Box2i renderWindow(const Scene& scene, const RenderOptions& options) {
    const deep::Box2i frame(Imath::V2i(0, 0),
                            Imath::V2i(scene.camera.width - 1, scene.camera.height - 1));
    if (!options.crop) return frame;
    const deep::Box2i& c = *options.crop;
    if (c.isEmpty() || c.min.x < 0 || c.min.y < 0 || c.max.x > frame.max.x || c.max.y > frame.max.y)
        throw deep::Error("crop " + std::to_string(c.min.x) + "," + std::to_string(c.min.y) + "," +
                          std::to_string(c.max.x) + "," + std::to_string(c.max.y) +
                          " is not inside the " + std::to_string(scene.camera.width) + "x" +
                          std::to_string(scene.camera.height) + " frame");
    return c;
}

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// fn(tile) for every tile of the frame, in parallel on options.threads.
template <class Fn>
void forEachTile(const Frame& frame, Fn&& fn) {
    const RenderOptions& options = frame.options;
    std::atomic<std::size_t> done{0};
    const std::size_t total = frame.grid.count();
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, total, 1),
            [&](const tbb::blocked_range<std::size_t>& r) {
                for (std::size_t i = r.begin(); i != r.end(); ++i) {
                    fn(frame.grid.tile(i));
                    const std::size_t d = ++done;
                    if (options.progress) options.progress(d, total);
                }
            },
            tbb::simple_partitioner());
    });
}

// Every tile rendered by renderTile(frame, tile, scratch, collapsed) with per-thread Scratch.
template <class Scratch, class RenderTile>
std::vector<deep::CollapsedTile> renderTiles(const Frame& frame, RenderTile renderTile,
                                             tbb::enumerable_thread_specific<Scratch>& scratch) {
    std::vector<deep::CollapsedTile> collapsed(frame.grid.count());
    forEachTile(frame, [&](const Tile& tile) {
        renderTile(frame, tile, scratch.local(), collapsed[tile.index]);
    });
    return collapsed;
}

// The deep image of the collapsed tiles over the window, in merge()'s canonical sample order
// (ties in depth broken by flags, mask and values), so that merging the tiles of a cropped farm
// render gives the whole frame's bits.
deep::DeepImage assemble(const Frame& frame, const std::vector<deep::CollapsedTile>& collapsed) {
    std::vector<const deep::CollapsedTile*> pointers;
    for (const auto& t : collapsed) pointers.push_back(&t);
    deep::DeepImage image =
        deep::assembleDeepImage(frame.window, frame.layout.channels, frame.layout.sampleLayout,
                                pointers, {frame.options.threads, {}});
    image.setDisplayWindow(deep::Box2i(
        Imath::V2i(0, 0), Imath::V2i(frame.scene.camera.width - 1, frame.scene.camera.height - 1)));
    image.setHasZBack(true);
    deep::MergeOptions mo;
    mo.threads = frame.options.threads;
    return deep::merge({&image}, mo);
}

void addStats(RenderStats& into, const RenderStats& s) {
    into.rays += s.rays, into.hits += s.hits, into.truncatedRays += s.truncatedRays;
    into.sampleTests += s.sampleTests, into.dicedMicropolygons += s.dicedMicropolygons;
}

void addStats(RenderStats& into, const MicropolygonStats& s) {
    into.hits += s.hits, into.sampleTests += s.sampleTests, into.dicedMicropolygons += s.diced;
}

void addCollapse(deep::CollapseStats& into, const TileSamples& samples) {
    const deep::CollapseStats st = samples.stats();
    const deep::CollapseStats* s = &st;
    into.inputSamples += s->inputSamples, into.outputSamples += s->outputSamples,
        into.copiedSamples += s->copiedSamples;
    into.layeringRepairs += s->layeringRepairs, into.limitMerges += s->limitMerges,
        into.pixelsOverLimit += s->pixelsOverLimit;
    into.maxMergeCost = std::max(into.maxMergeCost, s->maxMergeCost);
}

} // namespace

deep::DeepImage renderDeep(const Scene& scene, const RenderOptions& options,
                           RenderStats* statsOut) {
    const auto start = Clock::now();
    const Frame frame(scene, options, FrameUse::Deep);
    RenderStats stats;
    stats.setupSeconds = secondsSince(start);
    stats.aoSeconds = frame.aoSeconds;
    const auto renderStart = Clock::now();
    tbb::enumerable_thread_specific<RayTileScratch> rayScratch;
    tbb::enumerable_thread_specific<ReyesTileScratch> reyesScratch;
    deep::DeepImage image =
        assemble(frame, options.mode == VisibilityMode::Ray
                            ? renderTiles(frame, renderRayTile, rayScratch)
                            : renderTiles(frame, renderReyesTile, reyesScratch));
    stats.renderSeconds = secondsSince(renderStart);
    for (const RayTileScratch& s : rayScratch) {
        addStats(stats, s.stats);
        addCollapse(stats.collapse, s.samples);
    }
    for (const ReyesTileScratch& s : reyesScratch) {
        addStats(stats, s.dice.stats);
        addCollapse(stats.collapse, s.samples);
    }
    if (frame.micropolygons) {
        stats.patches = frame.micropolygons->patchCount();
        stats.micropolygons = frame.micropolygons->micropolygonCount();
    }
    stats.samples = image.sampleCount();
    if (statsOut) *statsOut = stats;
    return image;
}

deep::FlatImage renderFlat(const Scene& scene, const RenderOptions& options,
                           RenderStats* statsOut) {
    const auto start = Clock::now();
    const Frame frame(scene, options, FrameUse::FlatReference);
    RenderStats stats;
    stats.setupSeconds = secondsSince(start);
    const auto renderStart = Clock::now();
    deep::FlatImage flat(
        frame.window,
        deep::Box2i(Imath::V2i(0, 0), Imath::V2i(scene.camera.width - 1, scene.camera.height - 1)),
        {"R", "G", "B", "A"});
    tbb::enumerable_thread_specific<FlatTileScratch> scratch;
    forEachTile(frame,
                [&](const Tile& tile) { renderFlatTile(frame, tile, scratch.local(), flat); });
    stats.renderSeconds = secondsSince(renderStart);
    for (const FlatTileScratch& s : scratch) addStats(stats, s.stats);
    if (statsOut) *statsOut = stats;
    return flat;
}

} // namespace render
