#include "sh_lighting.h"

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr double kPi = 3.14159265358979323846;

} // namespace

std::array<float, 9> shBasis(const glm::vec3& d) {
    const float x = d.x, y = d.y, z = d.z;
    return {0.282095f,
            0.488603f * y,
            0.488603f * z,
            0.488603f * x,
            1.092548f * x * y,
            1.092548f * y * z,
            0.315392f * (3 * z * z - 1),
            1.092548f * x * z,
            0.546274f * (x * x - y * y)};
}

ShCoefficients shOfConstant(const glm::vec3& radiance) {
    ShCoefficients c;
    c.fill(glm::vec3(0));
    c[0] = radiance * float(4 * kPi * 0.282095); // integral of Y00 over the sphere
    return c;
}

ShCoefficients shOfLatLong(const std::function<glm::vec3(const glm::vec3&)>& radiance, int width,
                           int height) {
    std::array<glm::dvec3, 9> sum;
    sum.fill(glm::dvec3(0));
    for (int j = 0; j < height; ++j) {
        const double theta = (j + 0.5) * kPi / height;
        const double weight = (2 * kPi / width) * (kPi / height) * std::sin(theta);
        for (int i = 0; i < width; ++i) {
            const double phi = ((i + 0.5) / width - 0.5) * 2 * kPi;
            const glm::vec3 d(float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)),
                              float(-std::sin(theta) * std::cos(phi)));
            const glm::dvec3 l = glm::dvec3(radiance(d)) * weight;
            const std::array<float, 9> y = shBasis(d);
            for (int k = 0; k < 9; ++k) sum[std::size_t(k)] += l * double(y[std::size_t(k)]);
        }
    }
    ShCoefficients c;
    for (int k = 0; k < 9; ++k) c[std::size_t(k)] = glm::vec3(sum[std::size_t(k)]);
    return c;
}

glm::vec3 shDiffuse(const ShCoefficients& c, const glm::vec3& n) {
    // The clamped cosine's band factors over pi: 1, 2/3, 1/4.
    static constexpr float band[9] = {1.0f,  2 / 3.0f, 2 / 3.0f, 2 / 3.0f, 0.25f,
                                      0.25f, 0.25f,    0.25f,    0.25f};
    const std::array<float, 9> y = shBasis(n);
    glm::vec3 e(0);
    for (int k = 0; k < 9; ++k) e += c[std::size_t(k)] * (band[k] * y[std::size_t(k)]);
    return glm::max(e, glm::vec3(0));
}

} // namespace render
