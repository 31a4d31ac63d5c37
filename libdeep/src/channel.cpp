#include <deep/channel.h>

namespace deep {

const char* toString(ChannelType t) {
    switch (t) {
    case ChannelType::Uint: return "uint";
    case ChannelType::Half: return "half";
    case ChannelType::Float: return "float";
    }
    return "?";
}

const char* toString(ChannelRole r) {
    switch (r) {
    case ChannelRole::Color: return "color";
    case ChannelRole::Alpha: return "alpha";
    case ChannelRole::Id: return "id";
    }
    return "?";
}

int findChannel(const std::vector<Channel>& channels, const std::string& name) {
    for (std::size_t i = 0; i < channels.size(); ++i)
        if (channels[i].name == name) return int(i);
    return -1;
}

namespace {

// Splits "layer.sub.R" into ("layer.sub.", "R").
void splitLayer(const std::string& name, std::string& layer, std::string& base) {
    auto dot = name.rfind('.');
    if (dot == std::string::npos) {
        layer.clear();
        base = name;
    } else {
        layer = name.substr(0, dot + 1);
        base = name.substr(dot + 1);
    }
}

bool isAlphaName(const std::string& base) {
    return base == "A" || base == "AR" || base == "AG" || base == "AB";
}

} // namespace

void assignRoles(std::vector<Channel>& channels) {
    for (auto& c : channels) {
        std::string layer, base;
        splitLayer(c.name, layer, base);
        c.alpha = -1;
        if (c.type == ChannelType::Uint) c.role = ChannelRole::Id;
        else if (isAlphaName(base)) c.role = ChannelRole::Alpha;
        else c.role = ChannelRole::Color;
    }
    for (auto& c : channels) {
        if (c.role != ChannelRole::Color) continue;
        std::string layer, base;
        splitLayer(c.name, layer, base);
        // Per-channel alpha first (R -> AR), then the layer's A, then the base A.
        const std::string perChannel = (base == "R" || base == "G" || base == "B") ? "A" + base : "";
        const std::string candidates[] = {
            perChannel.empty() ? std::string() : layer + perChannel, layer + "A",
            perChannel.empty() ? std::string() : perChannel, "A"};
        for (const auto& name : candidates) {
            if (name.empty()) continue;
            int i = findChannel(channels, name);
            if (i >= 0 && channels[std::size_t(i)].role == ChannelRole::Alpha) {
                c.alpha = i;
                break;
            }
        }
    }
}

} // namespace deep
