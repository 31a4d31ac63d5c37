#include "world_geometry.h"

#include <deep/error.h>

#include <tiny_obj_loader.h>

#include <cmath>

namespace render {
namespace {

std::string where(const Scene& scene, const Object& o) {
    return scene.path + ": object \"" + o.name + "\"";
}

PolygonMesh objectSpaceMesh(const Scene& scene, const Object& o) {
    PolygonMesh m;
    auto& p = m.positions[0];
    if (o.shape.kind == ShapeKind::Quad) {
        const float hx = float(o.shape.size.x) * 0.5f, hy = float(o.shape.size.y) * 0.5f;
        p = {{-hx, -hy, 0}, {hx, -hy, 0}, {hx, hy, 0}, {-hx, hy, 0}};
        m.quads = {{0, 1, 2, 3}};
    } else if (o.shape.kind == ShapeKind::Box) {
        const glm::vec3 h = glm::vec3(o.shape.size) * 0.5f;
        for (int i = 0; i < 8; ++i)
            p.push_back({(i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z});
        // Counter-clockwise seen from outside.
        m.quads = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                   {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    } else { // Mesh
        tinyobj::ObjReaderConfig config;
        config.triangulate = true;
        config.vertex_color = false;
        tinyobj::ObjReader reader;
        if (!reader.ParseFromFile(o.shape.file, config)) {
            std::string e = reader.Error();
            while (!e.empty() && (e.back() == '\n' || e.back() == '\r')) e.pop_back();
            for (char& c : e)
                if (c == '\n') c = ' ';
            throw deep::Error(where(scene, o) + ": cannot read mesh " + o.shape.file + ": " + e);
        }
        const auto& verts = reader.GetAttrib().vertices;
        for (std::size_t i = 0; i + 2 < verts.size(); i += 3) {
            const glm::vec3 v(verts[i], verts[i + 1], verts[i + 2]);
            if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
                throw deep::Error(where(scene, o) + ": mesh " + o.shape.file +
                                  " has a non-finite vertex");
            p.push_back(v);
        }
        for (const auto& shape : reader.GetShapes()) {
            std::size_t index = 0;
            for (unsigned char count : shape.mesh.num_face_vertices) {
                if (count == 3) {
                    const auto& ix = shape.mesh.indices;
                    const auto a = std::uint32_t(ix[index].vertex_index),
                               b = std::uint32_t(ix[index + 1].vertex_index),
                               c = std::uint32_t(ix[index + 2].vertex_index);
                    if (a >= p.size() || b >= p.size() || c >= p.size())
                        throw deep::Error(where(scene, o) + ": mesh " + o.shape.file +
                                          " has a face index out of range");
                    m.quads.push_back({a, b, c, c});
                }
                index += count;
            }
        }
        if (m.quads.empty())
            throw deep::Error(where(scene, o) + ": mesh " + o.shape.file + " has no faces");
    }
    return m;
}

// Uniform scale factor of an affine matrix, or a negative value when the scale is not uniform
// (within 1e-4) in the directions that matter (all three for a sphere, x and y for a disk).
float uniformScale(const glm::dmat4& m, bool planar) {
    const double sx = glm::length(glm::dvec3(m[0])), sy = glm::length(glm::dvec3(m[1])),
                 sz = glm::length(glm::dvec3(m[2]));
    const double x = glm::dot(glm::dvec3(m[0]), glm::dvec3(m[1]));
    bool ok = std::abs(sx - sy) <= 1e-4 * sx && std::abs(x) <= 1e-4 * sx * sy;
    if (!planar)
        ok = ok && std::abs(sx - sz) <= 1e-4 * sx &&
             std::abs(glm::dot(glm::dvec3(m[0]), glm::dvec3(m[2]))) <= 1e-4 * sx * sz;
    return ok ? float(sx) : -1.0f;
}

} // namespace

std::vector<ObjectGeometry> buildWorldGeometry(const Scene& scene) {
    std::vector<ObjectGeometry> out;
    out.reserve(scene.objects.size());
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        ObjectGeometry g;
        g.object = int(i);
        g.kind = o.shape.kind;
        g.moving = o.moving;
        const glm::dmat4 xf[2] = {o.openTransform, o.closeTransform};
        if (o.shape.kind == ShapeKind::Sphere || o.shape.kind == ShapeKind::Disk) {
            const bool disk = o.shape.kind == ShapeKind::Disk;
            for (int t = 0; t < 2; ++t) {
                const float s = uniformScale(xf[t], disk);
                if (s <= 0)
                    throw deep::Error(where(scene, o) + ": a " + (disk ? "disk" : "sphere") +
                                      " needs a uniform scale (use a mesh for other shapes)");
                g.centre[t] = glm::vec3(xf[t] * glm::dvec4(0, 0, 0, 1));
                g.radius[t] = float(o.shape.radius) * s;
                g.normal[t] = glm::vec3(glm::normalize(glm::dvec3(xf[t][2])));
                g.axisU[t] = glm::vec3(glm::normalize(glm::dvec3(xf[t][0])));
                if (disk) { // a mirrored transform keeps the disk's +Z side as its front
                    g.normal[t] =
                        glm::normalize(glm::cross(glm::vec3(xf[t][0]), glm::vec3(xf[t][1])));
                }
            }
        } else {
            g.mesh = objectSpaceMesh(scene, o);
            auto& p0 = g.mesh.positions[0];
            auto& p1 = g.mesh.positions[1];
            p1.resize(p0.size());
            for (std::size_t v = 0; v < p0.size(); ++v) {
                const glm::dvec4 q(glm::dvec3(p0[v]), 1.0);
                p1[v] = glm::vec3(xf[1] * q);
                p0[v] = glm::vec3(xf[0] * q);
            }
        }
        out.push_back(std::move(g));
    }
    return out;
}

glm::vec3 quadNormal(const PolygonMesh& mesh, std::uint32_t q, float time01) {
    const glm::uvec4& ix = mesh.quads[q];
    auto at = [&](std::uint32_t v) {
        return glm::mix(mesh.positions[0][v], mesh.positions[1][v], time01);
    };
    const glm::vec3 a = at(ix[0]), b = at(ix[1]), c = at(ix[2]), d = at(ix[3]);
    glm::vec3 n =
        glm::cross(c - a, d - b); // the quad's diagonals: exact for planar quads and triangles
    if (ix[3] == ix[2]) n = glm::cross(b - a, c - a);
    const float len = glm::length(n);
    return len > 0 ? n / len : glm::vec3(0, 0, 1);
}

} // namespace render
