// holdout() with its working memory kept from call to call, for a stream's blocks: each thread's
// sample buffer and the result's arrays keep their capacity instead of mapping (and faulting in)
// fresh pages every block. The bits are holdout()'s.
#pragma once

#include <deep/holdout.h>

#include <memory>

namespace deep::detail {

class HoldoutRun {
public:
    HoldoutRun();
    ~HoldoutRun();
    HoldoutRun(const HoldoutRun&) = delete;
    HoldoutRun& operator=(const HoldoutRun&) = delete;

    /// result = holdout(src, mask, options), reusing `result`'s arrays and this object's
    /// buffers. One call at a time.
    void operator()(const DeepImage& src, const DeepImage& mask, const HoldoutOptions& options,
                    DeepImage& result);

private:
    struct Buffers;
    std::unique_ptr<Buffers> buffers_;
};

} // namespace deep::detail
