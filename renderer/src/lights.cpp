#include "lights.h"

#include <deep/error.h>

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

float smoothstep(float a, float b, float x) {
    if (b <= a) return x >= b ? 1.0f : 0.0f;
    const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}

glm::vec3 fromLatLong(float u, float v) {
    const float phi = (u - 0.5f) * 2 * kPi, theta = v * kPi;
    return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
}

} // namespace

LookupImage::LookupImage(const std::string& path) {
    OIIO::ImageBuf buf(path);
    if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT)) {
        std::string e = buf.geterror();
        std::replace(e.begin(), e.end(), '\n', ' ');
        throw deep::Error(path + ": cannot read the image: " + e);
    }
    const OIIO::ROI roi = buf.roi();
    width_ = roi.width(), height_ = roi.height();
    if (width_ < 1 || height_ < 1 ||
        std::size_t(width_) * std::size_t(height_) > (std::size_t(1) << 28))
        throw deep::Error(path + ": image size " + std::to_string(width_) + "x" +
                          std::to_string(height_) + " not usable");
    const int channels = roi.nchannels();
    std::vector<float> pixels(std::size_t(width_) * std::size_t(height_) * std::size_t(channels));
    buf.get_pixels(roi, OIIO::TypeDesc::FLOAT, pixels.data());
    texels_.resize(std::size_t(width_) * std::size_t(height_));
    for (std::size_t i = 0; i < texels_.size(); ++i) {
        const float* p = &pixels[i * std::size_t(channels)];
        glm::vec3 c = channels >= 3 ? glm::vec3(p[0], p[1], p[2]) : glm::vec3(p[0]);
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(c[k]) || c[k] < 0) c[k] = 0; // a bad texel must not poison a render
        texels_[i] = c;
    }
}

glm::vec3 LookupImage::lookup(float u, float v, bool wrapU) const {
    if (empty()) return glm::vec3(0);
    if (!wrapU) return lookupClamped(u, v);
    float x = u * width_ - 0.5f, y = v * height_ - 0.5f;
    if (!std::isfinite(x) || !std::isfinite(y)) return glm::vec3(0);
    y = std::clamp(y, 0.0f, float(height_ - 1));
    const int x0 = int(std::floor(x)), y0 = std::min(int(y), height_ - 1);
    const float fx = x - float(x0), fy = y - float(y0);
    auto col = [&](int xx) { return ((xx % width_) + width_) % width_; };
    const int y1 = std::min(y0 + 1, height_ - 1);
    auto at = [&](int xx, int yy) {
        return texels_[std::size_t(yy) * std::size_t(width_) + std::size_t(col(xx))];
    };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
           fy * ((1 - fx) * at(x0, y1) + fx * at(x0 + 1, y1));
}

LookupImage LookupImage::cosineConvolved(int width, int height) const {
    LookupImage out;
    out.width_ = width, out.height_ = height;
    out.texels_.assign(std::size_t(width) * std::size_t(height), glm::vec3(0));
    // Source directions on a coarse grid with their solid angles.
    const int sw = std::min(width_, 128), sh = std::min(height_, 64);
    std::vector<glm::vec3> dirs, radiance;
    std::vector<float> solidAngle;
    for (int j = 0; j < sh; ++j)
        for (int i = 0; i < sw; ++i) {
            const float u = (i + 0.5f) / sw, v = (j + 0.5f) / sh;
            dirs.push_back(fromLatLong(u, v));
            radiance.push_back(lookup(u, v, true));
            solidAngle.push_back((2 * kPi / sw) * (kPi / sh) * std::sin(v * kPi));
        }
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            const glm::vec3 n = fromLatLong((i + 0.5f) / width, (j + 0.5f) / height);
            glm::vec3 sum(0);
            for (std::size_t k = 0; k < dirs.size(); ++k) {
                const float c = glm::dot(n, dirs[k]);
                if (c > 0) sum += radiance[k] * c * solidAngle[k];
            }
            out.texels_[std::size_t(j) * std::size_t(width) + std::size_t(i)] = sum / kPi;
        }
    return out;
}

glm::vec2 LightSet::latLong(const glm::vec3& d) {
    const float u = 0.5f + std::atan2(d.x, -d.z) / (2 * kPi);
    const float v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    return {u, v};
}

LightSet::LightSet(const Scene& scene) {
    for (const Light& l : scene.lights) {
        Entry e;
        e.light = l;
        e.position = glm::vec3(l.position);
        e.axis = glm::normalize(glm::vec3(l.direction));
        const glm::vec3 helper =
            std::abs(e.axis.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        e.right = glm::normalize(glm::cross(e.axis, helper));
        e.up = glm::cross(e.right, e.axis);
        const float outer = glm::radians(float(l.coneAngleDegrees));
        e.cosOuter = std::cos(outer);
        e.cosInner = std::cos(outer - glm::radians(float(l.falloffDegrees)));
        e.tanCone = std::tan(outer);
        if (!l.texture.empty()) e.texture = LookupImage(l.texture);
        lights_.push_back(std::move(e));
    }
    environment_ = scene.environment.enabled();
    environmentColor_ = glm::vec3(scene.environment.color * scene.environment.intensity);
    if (!scene.environment.file.empty()) {
        environmentMap_ = LookupImage(scene.environment.file);
        environmentConvolved_ = environmentMap_.cosineConvolved(64, 32);
    }
}

bool LightSet::sample(std::size_t i, const glm::vec3& p, LightSample& out) const {
    const Entry& e = lights_[i];
    const glm::vec3 power = glm::vec3(e.light.color) * float(e.light.intensity);
    out.shadows = e.light.shadows;
    if (e.light.kind == LightKind::Directional) {
        out.toLight = -e.axis;
        out.distance = HUGE_VALF;
        out.radiance = power;
        return power != glm::vec3(0);
    }
    const glm::vec3 d = e.position - p;
    const float dist2 = glm::dot(d, d);
    if (dist2 <= 0) return false;
    out.distance = std::sqrt(dist2);
    out.toLight = d / out.distance;
    glm::vec3 radiance = power / dist2;
    if (e.light.kind == LightKind::Spot) {
        const glm::vec3 fromLight = -out.toLight;
        const float c = glm::dot(fromLight, e.axis);
        if (c <= e.cosOuter) return false;
        radiance *= smoothstep(e.cosOuter, e.cosInner, c);
        if (!e.texture.empty()) {
            // The image fills the square around the cone's circle at unit distance.
            const float x = glm::dot(fromLight, e.right) / c, y = glm::dot(fromLight, e.up) / c;
            radiance *=
                e.texture.lookup(0.5f + 0.5f * x / e.tanCone, 0.5f - 0.5f * y / e.tanCone, false);
        }
    }
    out.radiance = radiance;
    return radiance != glm::vec3(0);
}

bool LightSet::emit(std::size_t i, float u1, float u2, glm::vec3& origin, glm::vec3& direction,
                    float& solidAngle) const {
    const Entry& e = lights_[i];
    if (e.light.kind == LightKind::Directional) return false;
    // Uniform in cos(theta) from 1 down to the cone's (or -1: the whole sphere).
    const float cosMin = e.light.kind == LightKind::Spot ? e.cosOuter : -1.0f;
    const float c = 1 - u1 * (1 - cosMin), s = std::sqrt(std::max(0.0f, 1 - c * c));
    const float phi = 2 * kPi * u2;
    const glm::vec3 axis = e.light.kind == LightKind::Spot ? e.axis : glm::vec3(0, 1, 0);
    const glm::vec3 right = e.light.kind == LightKind::Spot ? e.right : glm::vec3(1, 0, 0);
    const glm::vec3 up = e.light.kind == LightKind::Spot ? e.up : glm::vec3(0, 0, 1);
    origin = e.position;
    direction = glm::normalize(axis * c + right * (s * std::cos(phi)) + up * (s * std::sin(phi)));
    solidAngle = 2 * kPi * (1 - cosMin);
    return true;
}

bool LightSet::emitParallel(std::size_t i, float u1, float u2, const glm::vec3& centre,
                            float radius, glm::vec3& origin, glm::vec3& direction,
                            float& area) const {
    const Entry& e = lights_[i];
    if (e.light.kind != LightKind::Directional) return false;
    const float r = radius * std::sqrt(u1), phi = 2 * kPi * u2;
    // Twice the radius back: outside the sphere with room to spare.
    origin =
        centre + e.right * (r * std::cos(phi)) + e.up * (r * std::sin(phi)) - e.axis * (2 * radius);
    direction = e.axis;
    area = kPi * radius * radius;
    return true;
}

glm::vec3 LightSet::environmentRadiance(const glm::vec3& d) const {
    if (!environment_) return glm::vec3(0);
    if (environmentMap_.empty()) return environmentColor_;
    const glm::vec2 uv = latLong(d);
    return environmentColor_ * environmentMap_.lookup(uv.x, uv.y, true);
}

glm::vec3 LightSet::environmentDiffuse(const glm::vec3& n) const {
    if (!environment_) return glm::vec3(0);
    if (environmentMap_.empty()) return environmentColor_;
    const glm::vec2 uv = latLong(n);
    return environmentColor_ * environmentConvolved_.lookup(uv.x, uv.y, true);
}

void LightSet::projectEnvironmentToSh() {
    if (!environment_) {
        sh_.fill(glm::vec3(0));
    } else if (environmentMap_.empty()) {
        sh_ = shOfConstant(environmentColor_);
    } else {
        sh_ = shOfLatLong([this](const glm::vec3& d) { return environmentRadiance(d); },
                          std::min(environmentMap_.width(), 1024),
                          std::min(environmentMap_.height(), 512));
    }
}

glm::vec3 LightSet::environmentSpecular(const glm::vec3& r, float roughness) const {
    if (!environment_) return glm::vec3(0);
    if (environmentMap_.empty()) return environmentColor_;
    return glm::mix(environmentRadiance(r), environmentDiffuse(r),
                    std::clamp(roughness, 0.0f, 1.0f));
}

} // namespace render
