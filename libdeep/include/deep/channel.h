// Channel descriptions: name, type as stored in the file, and the role that decides how
// operations treat the channel.
#pragma once

#include <string>
#include <vector>

namespace deep {

/// Storage type in the file; the values equal OpenEXR's Imf::PixelType.
enum class ChannelType { Uint = 0, Half = 1, Float = 2 };

/// How operations treat a channel. Depth (Z, ZBack) and the mask and flag channels are not
/// channels of the list: they are fixed members of every DeepImage.
enum class ChannelRole {
    Color, ///< premultiplied by its alpha, composited (R, G, B, AOVs)
    Alpha, ///< A, or AR/AG/AB (per-channel alpha)
    Id,    ///< UINT channels (object ids): carried, never blended
};

struct Channel {
    std::string name;
    ChannelType type = ChannelType::Half;
    ChannelRole role = ChannelRole::Color;
    int alpha = -1; ///< for Color: index of the alpha channel it is premultiplied by, -1 if none
};

const char* toString(ChannelType t);
const char* toString(ChannelRole r);

/// Assigns roles and alpha pairs by OpenEXR naming: `A`, `AR`, `AG`, `AB` (and `layer.A`...) are
/// alpha; `R` pairs with `AR` when present, else `A`; `layer.X` pairs with the layer's own alpha
/// when present, else the base one; UINT channels are ids.
void assignRoles(std::vector<Channel>& channels);

/// Index of the channel named `name`, or -1.
int findChannel(const std::vector<Channel>& channels, const std::string& name);

} // namespace deep
