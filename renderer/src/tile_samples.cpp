#include "tile_samples.h"

namespace render {

void TileSamples::start(const Scene& scene, const OutputLayout& layout,
                        const RenderOptions& options, const deep::Box2i& tile,
                        deep::HitOrder order) {
    scene_ = &scene;
    valueCount_ = layout.valueCount;
    volumeAov_ = options.aovs.volume;
    if (!acc_) acc_.emplace(tile, layout.valueCount, options.collapse);
    saved_ += pre_.saved();
    // Hits in any order are bucketed by pixel only where the pre-clusters then fold them (else
    // the accumulator's own buffers bucket them).
    pre_.configure(options.collapse, layout.valueCount, true);
    bucketed_ = order == deep::HitOrder::Any && pre_.enabled();
    if (bucketed_) buckets_.start(tile, layout.valueCount);
    acc_->reset(tile, bucketed_ ? deep::HitOrder::PixelByPixel : order);
    pixelOpen_ = false;
}

void TileSamples::add(const SampleSite& at, const deep::Hit& hit) {
    if (bucketed_) {
        buckets_.add(at.x, at.y, hit);
        return;
    }
    addInOrder(at.x, at.y, hit);
}

void TileSamples::addInOrder(int x, int y, const deep::Hit& hit) {
    if (!pre_.enabled()) {
        acc_->addHit(x, y, hit);
        return;
    }
    if (pixelOpen_ && (x != px_ || y != py_)) endPixel();
    pixelOpen_ = true;
    px_ = x;
    py_ = y;
    pre_.add(*acc_, x, y, hit);
}

void TileSamples::endPixel() {
    if (pixelOpen_) pre_.flush(*acc_, px_, py_);
    pixelOpen_ = false;
}

void TileSamples::collapse(deep::CollapsedTile& out) {
    if (bucketed_)
        buckets_.drain([this](int x, int y, const deep::Hit& h) { addInOrder(x, y, h); });
    endPixel();
    acc_->collapse(out);
}

deep::CollapseStats TileSamples::stats() const {
    if (!acc_) return {};
    deep::CollapseStats s = acc_->stats();
    s.inputSamples += saved_ + pre_.saved();
    return s;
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
    add(at, hit);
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
        add(at, hit);
    }
}

} // namespace render
