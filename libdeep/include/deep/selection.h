// Choosing samples for an edit: by an id channel value, by depth, or both.
#pragma once

#include <deep/deep_image.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace deep {

/// Which samples an edit applies to. The default selects every sample. The id and depth
/// criteria combine with AND; `invert` then takes the complement of the result.
struct SampleSelection {
    /// Id criterion: the sample's value in this channel equals `idValue` (a UINT channel exactly;
    /// a HALF/FLOAT channel after rounding to the nearest integer, NaN never equal). Empty: none.
    std::string idChannel;
    std::int64_t idValue = 0;
    /// Depth criterion, the same rule as cropDepth(): a point sample is selected when
    /// near <= Z <= far, a volume sample when [Z, ZBack] overlaps [near, far] with positive
    /// length (touching an end is not enough).
    bool useDepth = false;
    float near = 0.0f, far = 0.0f;
    bool depthOutside = false; ///< select by the complement of the depth criterion
    bool invert = false;       ///< complement of the whole selection

    static SampleSelection all() { return {}; }
    static SampleSelection byId(const std::string& channel, std::int64_t value);
    static SampleSelection byDepth(float near, float far, bool outside = false);
};

/// A selection bound to one image: the id channel is looked up once. Throws Error when the id
/// channel does not exist or the depth range is not one (near > far, NaN).
class SampleSelector {
public:
    SampleSelector(const DeepImage& image, const SampleSelection& selection);
    /// True when sample `i` (an index into the image's per-sample arrays) is selected.
    bool operator()(std::size_t i) const;

private:
    const DeepImage& image_;
    SampleSelection sel_;
    int idChannel_ = -1;
    bool idIsUint_ = false;
};

} // namespace deep
