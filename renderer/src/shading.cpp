#include "shading.h"

#include <deep/error.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace render {

AovSet parseAovs(const std::string& list) {
    AovSet a;
    std::stringstream s(list);
    std::string item;
    while (std::getline(s, item, ',')) {
        if (item == "id")
            a.id = true;
        else if (item == "N")
            a.normal = true;
        else if (item == "P")
            a.position = true;
        else if (!item.empty())
            throw deep::Error("unknown AOV \"" + item + "\" (expected id, N or P)");
    }
    return a;
}

OutputLayout makeOutputLayout(const AovSet& aovs, bool halfColour) {
    OutputLayout l;
    const deep::ChannelType colour =
        halfColour ? deep::ChannelType::Half : deep::ChannelType::Float;
    auto add = [&](const std::string& name, deep::ChannelType type) {
        l.channels.push_back({name, type});
        return int(l.channels.size()) - 1;
    };
    // Alphabetical, as OpenEXR stores channels; the layout maps hit values to them.
    std::vector<std::string> names = {"A", "B", "G", "R"};
    if (aovs.normal) names.insert(names.end(), {"N.x", "N.y", "N.z"});
    if (aovs.position) names.insert(names.end(), {"P.x", "P.y", "P.z"});
    if (aovs.id) names.push_back("id");
    std::sort(names.begin(), names.end());
    for (const std::string& n : names)
        add(n, n == "id" ? deep::ChannelType::Uint
                         : (n.size() == 1 ? colour : deep::ChannelType::Float));
    deep::assignRoles(l.channels);
    auto index = [&](const std::string& n) { return deep::findChannel(l.channels, n); };
    l.sampleLayout.valueChannels = {index("R"), index("G"), index("B")};
    if (aovs.normal)
        for (const char* n : {"N.x", "N.y", "N.z"})
            l.sampleLayout.valueChannels.push_back(index(n));
    if (aovs.position)
        for (const char* n : {"P.x", "P.y", "P.z"})
            l.sampleLayout.valueChannels.push_back(index(n));
    l.sampleLayout.alphaChannel = index("A");
    l.sampleLayout.idChannel = aovs.id ? index("id") : -1;
    l.valueCount = int(l.sampleLayout.valueChannels.size());
    return l;
}

float Shader::shade(const ShadingPoint& p, float* values) const {
    const Object& o = scene_.objects[std::size_t(p.object)];
    const float alpha = float(o.material.opacity);
    int k = 0;
    if (o.matte) {
        values[k++] = 0, values[k++] = 0, values[k++] = 0;
    } else {
        const float facing = std::abs(glm::dot(p.normal, p.toCamera));
        const glm::vec3 c =
            glm::vec3(o.material.emission) + glm::vec3(o.material.color) * (0.25f + 0.75f * facing);
        values[k++] = c.r * alpha, values[k++] = c.g * alpha, values[k++] = c.b * alpha;
    }
    const float w = o.matte ? 0.0f : alpha;
    if (aovs_.normal)
        values[k++] = p.normal.x * w, values[k++] = p.normal.y * w, values[k++] = p.normal.z * w;
    if (aovs_.position)
        values[k++] = p.position.x * w, values[k++] = p.position.y * w,
        values[k++] = p.position.z * w;
    return alpha;
}

} // namespace render
