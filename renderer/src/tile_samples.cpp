#include "tile_samples.h"

namespace render {

void TileSamples::start(const Scene& scene, const OutputLayout& layout,
                        const RenderOptions& options, const deep::Box2i& tile,
                        deep::HitOrder order) {
    scene_ = &scene;
    valueCount_ = layout.valueCount;
    volumeAov_ = options.aovs.volume;
    if (!acc_) acc_.emplace(tile, layout.valueCount, options.collapse);
    acc_->reset(tile, order);
}

void TileSamples::addSurface(const SampleSite& at, int object, const SurfaceSample& s) {
    const Object& o = scene_->objects[std::size_t(object)];
    deep::Hit hit;
    hit.mask = at.mask;
    hit.zFront = hit.zBack = s.depth;
    hit.alpha = s.alpha;
    hit.values = s.values;
    hit.flags = deep::kFlagHardSurface | (o.matte ? deep::kFlagMatte : deep::Flags(0));
    hit.id = o.id;
    hit.normal = std::array<float, 3>{s.normal.x, s.normal.y, s.normal.z};
    acc_->addHit(at.x, at.y, hit);
}

void TileSamples::addVolume(const SampleSite& at, const std::vector<VolumeSegment>& segments) {
    for (const VolumeSegment& v : segments) {
        volumeValues_.assign(std::size_t(valueCount_), 0.0f);
        for (int k = 0; k < 3; ++k) volumeValues_[std::size_t(k)] = v.color[k];
        if (volumeAov_) // the last three values
            for (int k = 0; k < 3; ++k)
                volumeValues_[std::size_t(valueCount_ - 3 + k)] = v.color[k];
        deep::Hit hit;
        hit.mask = at.mask;
        hit.zFront = v.tFront;
        hit.zBack = v.tBack;
        hit.alpha = v.alpha;
        hit.values = volumeValues_.data();
        hit.flags = deep::kFlagsNone;
        hit.id = scene_->media[v.medium].id;
        acc_->addHit(at.x, at.y, hit);
    }
}

} // namespace render
