#include "micropolygons.h"

#include <algorithm>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;
constexpr int kMaxGridEdge = 32;   // micropolygons along a grid side
constexpr int kMaxGridSize = 256;  // micropolygons a grid
constexpr int kMaxSplitDepth = 24; // for patches crossing the near plane
// A moving grid's micropolygons are bounded per time slice: a power of two of them, up to
// kMaxSlices, chosen so that no vertex moves more than kSliceMotion pixels in one. Each tile
// groups its rays by the finest slicing once; a coarser one takes whole runs of it.
constexpr int kMaxSlices = 64;
constexpr float kSliceMotion = 1.0f;
// With a lens, a tile groups its rays by lens point on a grid of this many cells a side, and a
// static micropolygon visits, per cell, the pixels its corners can reach from the cell's points.
// 8 (64 cells) beat 4, 16 and 32 on defocus_focus_near and defocus_focus_far (docs/renderer.md).
constexpr int kLensCells = 8;

// Surface point and normal of primitive `prim` at (u, v), time step `step` (0 open, 1 close).
void evaluate(const ObjectGeometry& g, std::uint32_t prim, float u, float v, int step, glm::vec3& p,
              glm::vec3& n) {
    switch (g.kind) {
    case ShapeKind::Sphere: {
        const float phi = 2.0f * kPi * u, theta = kPi * v;
        const glm::vec3 d(std::sin(theta) * std::cos(phi), std::cos(theta),
                          std::sin(theta) * std::sin(phi));
        p = g.centre[step] + g.radius[step] * d;
        n = d;
        return;
    }
    case ShapeKind::Disk: {
        const float phi = 2.0f * kPi * u;
        const glm::vec3 a = g.axisU[step], b = glm::normalize(glm::cross(g.normal[step], a));
        p = g.centre[step] + g.radius[step] * v * (std::cos(phi) * a + std::sin(phi) * b);
        n = g.normal[step];
        return;
    }
    default: {
        const glm::uvec4& ix = g.mesh.quads[prim];
        const auto& pos = g.mesh.positions[step];
        const glm::vec3 bottom = glm::mix(pos[ix[0]], pos[ix[1]], u),
                        top = glm::mix(pos[ix[3]], pos[ix[2]], u);
        p = glm::mix(bottom, top, v);
        n = quadNormal(g.mesh, prim, float(step));
        return;
    }
    }
}

float edge(const glm::vec2& a, const glm::vec2& b, const glm::vec2& p) {
    return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// Consistent tie rule for points exactly on an edge, so a shared edge claims them once.
bool ownsEdge(const glm::vec2& a, const glm::vec2& b) {
    return b.y > a.y || (b.y == a.y && b.x < a.x);
}

// A triangle's edge functions, set up once for all the points tested against it: the same
// arithmetic, in the same order, as setting it up for each point.
struct TriangleSetup {
    glm::vec2 from[3], dir[3]; // edge k from `from` along `dir`: (B, C), (C, A), (A, B)
    bool owns[3] = {};
    bool valid = false, swapped = false;
    float inv = 0;

    void set(const glm::vec2& a, const glm::vec2& b, const glm::vec2& c) {
        float area = edge(a, b, c);
        valid = area != 0.0f;
        if (!valid) return;
        swapped = area < 0.0f;
        glm::vec2 A = a, B = b, C = c;
        if (swapped) std::swap(B, C), area = -area;
        from[0] = B, dir[0] = C - B, owns[0] = ownsEdge(B, C);
        from[1] = C, dir[1] = A - C, owns[1] = ownsEdge(C, A);
        from[2] = A, dir[2] = B - A, owns[2] = ownsEdge(A, B);
        inv = 1.0f / area;
    }

    // Barycentric weights of p (of the caller's a, b, c), false when outside (or degenerate).
    bool weights(const glm::vec2& p, float w[3]) const {
        if (!valid) return false;
        float e[3];
        for (int k = 0; k < 3; ++k) {
            // edge(from, from + dir, p)
            e[k] = dir[k].x * (p.y - from[k].y) - dir[k].y * (p.x - from[k].x);
            if (e[k] < 0) return false;
        }
        for (int k = 0; k < 3; ++k)
            if (e[k] == 0 && !owns[k]) return false;
        w[0] = e[0] * inv;
        if (!swapped)
            w[1] = e[1] * inv, w[2] = e[2] * inv;
        else
            w[1] = e[2] * inv, w[2] = e[1] * inv;
        return true;
    }
};

// A micropolygon's raster bound over the shutter, grown by its circle of confusion: per time
// slice (cuts + 1 bounds) when it moves, and over all of them.
struct SliceBound {
    glm::vec2 lo[kMaxSlices + 1], hi[kMaxSlices + 1];
    int cuts = 0;
    float x0 = HUGE_VALF, y0 = HUGE_VALF, x1 = -HUGE_VALF, y1 = -HUGE_VALF;
};

} // namespace

MicropolygonRenderer::MicropolygonRenderer(const std::vector<ObjectGeometry>& geometry,
                                           const CameraModel& camera, float shadingRate,
                                           const deep::Box2i& window, int tileSize)
    : geometry_(geometry), camera_(camera), shadingRate_(shadingRate), window_(window),
      tileSize_(tileSize) {
    tilesX_ = (window.max.x - window.min.x + tileSize) / tileSize;
    tilesY_ = (window.max.y - window.min.y + tileSize) / tileSize;
    for (std::uint32_t gi = 0; gi < geometry.size(); ++gi) {
        const ObjectGeometry& g = geometry[gi];
        if (g.kind == ShapeKind::Sphere) {
            for (int i = 0; i < 8; ++i)
                for (int j = 0; j < 4; ++j)
                    split(gi, 0, i / 8.0f, (i + 1) / 8.0f, j / 4.0f, (j + 1) / 4.0f);
        } else if (g.kind == ShapeKind::Disk) {
            for (int i = 0; i < 8; ++i) split(gi, 0, i / 8.0f, (i + 1) / 8.0f, 0.0f, 1.0f);
        } else {
            for (std::uint32_t q = 0; q < g.mesh.quads.size(); ++q) split(gi, q, 0, 1, 0, 1);
        }
    }
    tilePatches_.resize(std::size_t(tilesX_) * std::size_t(tilesY_));
    for (std::uint32_t i = 0; i < patches_.size(); ++i) {
        const Patch& p = patches_[i];
        const int tx0 = std::max(0, int(std::floor((p.x0 - window.min.x) / tileSize)));
        const int ty0 = std::max(0, int(std::floor((p.y0 - window.min.y) / tileSize)));
        const int tx1 = std::min(tilesX_ - 1, int(std::floor((p.x1 - window.min.x) / tileSize)));
        const int ty1 = std::min(tilesY_ - 1, int(std::floor((p.y1 - window.min.y) / tileSize)));
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
                tilePatches_[std::size_t(ty) * std::size_t(tilesX_) + std::size_t(tx)].push_back(i);
        micropolygons_ += std::uint64_t(p.nu) * p.nv;
    }
}

void MicropolygonRenderer::split(std::uint32_t gi, std::uint32_t prim, float u0, float u1, float v0,
                                 float v1) {
    struct Item {
        float u0, u1, v0, v1;
        int depth;
    };
    std::vector<Item> stack{{u0, u1, v0, v1, 0}};
    const ObjectGeometry& g = geometry_[gi];
    const Camera& cam = camera_.camera();
    const float sideRate = std::sqrt(shadingRate_);
    constexpr int E = 5; // evaluation grid for bounds and size estimates
    glm::vec3 raster[2][E][E], world[E][E];
    const float ppu = camera_.pixelsPerScreenUnit();
    while (!stack.empty()) {
        const Item it = stack.back();
        stack.pop_back();
        int behind = 0, beyond = 0;
        float x0 = HUGE_VALF, y0 = HUGE_VALF, x1 = -HUGE_VALF, y1 = -HUGE_VALF, coc = 0;
        const int steps = g.moving ? 2 : 1;
        for (int s = 0; s < steps; ++s)
            for (int j = 0; j < E; ++j)
                for (int i = 0; i < E; ++i) {
                    glm::vec3 p, n;
                    evaluate(g, prim, it.u0 + (it.u1 - it.u0) * i / (E - 1),
                             it.v0 + (it.v1 - it.v0) * j / (E - 1), s, p, n);
                    const glm::vec3 r = camera_.project(p, 0, 0);
                    raster[s][j][i] = r;
                    if (s == 0) world[j][i] = p;
                    if (r.z <= cam.nearDepth) {
                        ++behind;
                        continue;
                    }
                    if (r.z > cam.farDepth) ++beyond;
                    x0 = std::min(x0, r.x), x1 = std::max(x1, r.x), y0 = std::min(y0, r.y),
                    y1 = std::max(y1, r.y);
                    coc = std::max(coc, camera_.confusionRadiusPixels(r.z));
                }
        const int total = steps * E * E;
        if (behind == total || beyond == total) continue;
        auto splitHalf = [&](bool alongU) {
            if (alongU) {
                const float m = 0.5f * (it.u0 + it.u1);
                stack.push_back({it.u0, m, it.v0, it.v1, it.depth + 1});
                stack.push_back({m, it.u1, it.v0, it.v1, it.depth + 1});
            } else {
                const float m = 0.5f * (it.v0 + it.v1);
                stack.push_back({it.u0, it.u1, it.v0, m, it.depth + 1});
                stack.push_back({it.u0, it.u1, m, it.v1, it.depth + 1});
            }
        };
        if (behind > 0) { // crosses the near plane: split towards it, drop what stays too small
            if (it.depth < kMaxSplitDepth) splitHalf(it.depth % 2 == 0);
            continue;
        }
        // Curved patches bulge between evaluation points: pad the bound.
        const float pad = 1.0f + coc + 0.05f * std::max(x1 - x0, y1 - y0);
        x0 -= pad, y0 -= pad, x1 += pad, y1 += pad;
        if (x1 < window_.min.x || y1 < window_.min.y || x0 > window_.max.x + 1 ||
            y0 > window_.max.y + 1)
            continue;
        // Sizes in pixels at shutter open. Curved surfaces use their unforeshortened size (world
        // length over depth): a silhouette seen edge-on would otherwise get long facets whose
        // chords cut into the outline.
        const bool curved = g.kind == ShapeKind::Sphere || g.kind == ShapeKind::Disk;
        float lenU = 0, lenV = 0;
        for (int j = 0; j < E; ++j) {
            float lu = 0, lv = 0;
            for (int i = 0; i + 1 < E; ++i) {
                if (curved) {
                    lu += glm::length(world[j][i + 1] - world[j][i]) * ppu /
                          std::min(raster[0][j][i].z, raster[0][j][i + 1].z);
                    lv += glm::length(world[i + 1][j] - world[i][j]) * ppu /
                          std::min(raster[0][i][j].z, raster[0][i + 1][j].z);
                } else {
                    lu += glm::length(glm::vec2(raster[0][j][i + 1]) - glm::vec2(raster[0][j][i]));
                    lv += glm::length(glm::vec2(raster[0][i + 1][j]) - glm::vec2(raster[0][i][j]));
                }
            }
            lenU = std::max(lenU, lu), lenV = std::max(lenV, lv);
        }
        const int nu = std::max(1, int(std::ceil(lenU / sideRate))),
                  nv = std::max(1, int(std::ceil(lenV / sideRate)));
        if (nu <= kMaxGridEdge && nv <= kMaxGridEdge && nu * nv <= kMaxGridSize) {
            patches_.push_back({gi, prim, it.u0, it.u1, it.v0, it.v1, std::uint16_t(nu),
                                std::uint16_t(nv), x0, y0, x1, y1});
        } else {
            splitHalf(lenU >= lenV);
        }
    }
}

// One renderTile call: each patch bucketed to the tile diced and shaded at its grid vertices,
// then every micropolygon of the grid tested at the camera samples its bound covers.
class MicropolygonRenderer::TileRun {
public:
    TileRun(const MicropolygonRenderer& mp, const MicropolygonTile& tile,
            const VertexShading& shading, Scratch& sc, TileSamples& out)
        : mp_(mp), cam_(mp.camera_.camera()), tile_(tile), shading_(shading), sc_(sc), out_(out),
          lens_(cam_.apertureRadius > 0) {}

    void run() {
        const auto& list = mp_.tilePatches_[std::size_t(tile_.row) * std::size_t(mp_.tilesX_) +
                                            std::size_t(tile_.column)];
        bool moving = false;
        for (const std::uint32_t pi : list)
            moving |= mp_.geometry_[mp_.patches_[pi].geometry].moving;
        if (moving) groupRaysBySlice();
        if (lens_) groupRaysByLensCell();
        for (const std::uint32_t pi : list) {
            const Patch& pa = mp_.patches_[pi];
            const ObjectGeometry& g = mp_.geometry_[pa.geometry];
            dice(pi);
            const int cols = pa.nu + 1;
            for (int j = 0; j < pa.nv; ++j)
                for (int i = 0; i < pa.nu; ++i) {
                    const std::size_t c[4] = {
                        std::size_t(j * cols + i), std::size_t(j * cols + i + 1),
                        std::size_t((j + 1) * cols + i + 1), std::size_t((j + 1) * cols + i)};
                    if (g.moving && !lens_ && missesTile(c)) continue;
                    SliceBound b;
                    if (!bound(g, c, b)) continue;
                    if (!g.moving && !lens_) { // the triangles stay put: set up once
                        const glm::vec2 q0(sc_.r0[c[0]]), q1(sc_.r0[c[1]]), q2(sc_.r0[c[2]]),
                            q3(sc_.r0[c[3]]);
                        still_[0].set(q0, q1, q2);
                        still_[1].set(q0, q2, q3);
                    }
                    if (!g.moving && lens_) // where each lens point moves the corners
                        for (int k = 0; k < 4; ++k) {
                            const glm::vec3& r = sc_.r0[c[k]];
                            lensCorner_[k] = glm::vec3(r.x, r.y, mp_.camera_.lensShiftPixels(r.z));
                            lensPoint_[k] = mp_.camera_.lensPoint(sc_.p0[c[k]]);
                        }
                    if (!g.moving && lens_) setLensBox();
                    sample(g, c, b);
                }
        }
    }

private:
    // Finest time slice of a camera sample. Scaling by a power of two is exact, so its slice
    // of a coarser slicing (kMaxSlices / slices of them) is the one that slicing's cuts give.
    static int sliceOf(const CameraSample& s) {
        return std::max(0, std::min(kMaxSlices - 1, int(s.time * float(kMaxSlices))));
    }

    // Each pixel's rays grouped by time slice (counting sort), so that a moving micropolygon
    // visits, per slice, only the pixels under that slice's bound and only their rays in it.
    void groupRaysBySlice() {
        const std::size_t pixels = std::size_t(tile_.pixels.max.x - tile_.pixels.min.x + 1) *
                                   std::size_t(tile_.pixels.max.y - tile_.pixels.min.y + 1);
        const std::size_t rays = std::size_t(tile_.raysPerPixel);
        sc_.sliceStart.assign(pixels * (kMaxSlices + 1), 0);
        sc_.sliceRays.resize(pixels * rays);
        for (std::size_t p = 0; p < pixels; ++p) {
            std::uint32_t* start = &sc_.sliceStart[p * (kMaxSlices + 1)];
            const CameraSample* row = &tile_.samples[p * rays];
            for (std::size_t r = 0; r < rays; ++r) ++start[sliceOf(row[r]) + 1];
            for (int k = 0; k < kMaxSlices; ++k) start[k + 1] += start[k];
            std::uint32_t fill[kMaxSlices];
            std::copy(start, start + kMaxSlices, fill);
            for (std::size_t r = 0; r < rays; ++r)
                sc_.sliceRays[p * rays + fill[sliceOf(row[r])]++] = std::uint16_t(r);
        }
    }

    // The grid vertices of patch `pi`: world positions at both shutter ends, raster positions,
    // shaded values and alpha.
    void dice(std::uint32_t pi) {
        const Patch& pa = mp_.patches_[pi];
        const ObjectGeometry& g = mp_.geometry_[pa.geometry];
        const CameraModel& camera = mp_.camera_;
        const int nu = pa.nu, nv = pa.nv, cols = nu + 1, nVerts = (nu + 1) * (nv + 1);
        const int valueCount = int(sc_.hitValues.size());
        sc_.p0.resize(std::size_t(nVerts)), sc_.p1.resize(std::size_t(nVerts)),
            sc_.n.resize(std::size_t(nVerts));
        sc_.r0.resize(std::size_t(nVerts)), sc_.r1.resize(std::size_t(nVerts));
        sc_.values.resize(std::size_t(nVerts) * std::size_t(valueCount)),
            sc_.alpha.resize(std::size_t(nVerts));
        const std::size_t lights = lightsPerSample();
        sc_.visibility.resize(std::size_t(nVerts) * lights), sc_.sampleVisibility.resize(lights);
        for (int j = 0; j <= nv; ++j)
            for (int i = 0; i <= nu; ++i) {
                const std::size_t k = std::size_t(j * cols + i);
                const float u = pa.u0 + (pa.u1 - pa.u0) * float(i) / float(nu);
                const float v = pa.v0 + (pa.v1 - pa.v0) * float(j) / float(nv);
                glm::vec3 n1;
                evaluate(g, pa.primitive, u, v, 0, sc_.p0[k], sc_.n[k]);
                if (g.moving)
                    evaluate(g, pa.primitive, u, v, 1, sc_.p1[k], n1);
                else
                    sc_.p1[k] = sc_.p0[k];
                sc_.r0[k] = camera.project(sc_.p0[k], 0, 0);
                sc_.r1[k] = g.moving ? camera.project(sc_.p1[k], 0, 0) : sc_.r0[k];
            }
        if (g.moving) {
            // The slicing for the grid's fastest vertex (those behind the camera plane only
            // clip), then the inner cuts of bound(), once a vertex.
            float motion = 0;
            for (std::size_t k = 0; k < std::size_t(nVerts); ++k) {
                const glm::vec3 a = sc_.r0[k], b = sc_.r1[k];
                if (a.z > cam_.nearDepth && b.z > cam_.nearDepth)
                    motion = std::max({motion, std::abs(b.x - a.x), std::abs(b.y - a.y)});
            }
            slices_ = 1;
            while (slices_ < kMaxSlices && motion > kSliceMotion * float(slices_)) slices_ *= 2;
            const std::size_t inner = std::size_t(slices_ - 1);
            sc_.rSlices.resize(std::size_t(nVerts) * inner);
            for (std::size_t k = 0; k < std::size_t(nVerts); ++k)
                for (int t = 1; t < slices_; ++t)
                    sc_.rSlices[k * inner + std::size_t(t - 1)] = camera.project(
                        glm::mix(sc_.p0[k], sc_.p1[k], float(t) / float(slices_)), 0, 0);
        }
        for (int j = 0; j <= nv; ++j)
            for (int i = 0; i <= nu; ++i) {
                const std::size_t k = std::size_t(j * cols + i);
                // Shaded where the vertex is when the shutter opens.
                const float open = float(cam_.shutterOpen);
                const glm::vec3 at = g.moving ? glm::mix(sc_.p0[k], sc_.p1[k], open) : sc_.p0[k];
                ShadingPoint sp{at, sc_.n[k], glm::normalize(camera.origin() - at), g.object};
                sp.time = open;
                sp.seed = hash4(pi, std::uint32_t(k), 0x5EEDu, 0u);
                if (shading_.specularWidening > 0)
                    sp.normalVariance = shading_.specularWidening * neighbourAngle2(i, j, nu, nv);
                if (lights) sp.deferredVisibility = &sc_.visibility[k * lights];
                if (shading_.specularFilter == SpecularFilter::Footprint) {
                    sp.footprint = footprint(i, j, nu, nv, sc_.n);
                    const NormalFootprint d = footprint(i, j, nu, nv, sc_.p0);
                    sp.footprintPositionU = d.spanU, sp.footprintPositionV = d.spanV;
                    sp.cameraDistance = glm::length(camera.origin() - at);
                }
                if (shading_.hbao) {
                    const glm::vec3 r = camera.project(at, 0, 0);
                    sp.ao = aoAtRaster(*shading_.aoBuffer, *shading_.hbao, r.x, r.y);
                }
                sc_.alpha[k] = shading_.shader->shade(sp, &sc_.values[k * std::size_t(valueCount)]);
            }
        sc_.stats.diced += std::uint64_t(nu) * std::uint64_t(nv);
    }

    // Lights whose specular is shaded at the camera samples (0: none, at the vertices).
    std::size_t lightsPerSample() const {
        return shading_.specularFilter == SpecularFilter::PerSample
                   ? shading_.shader->lights().size()
                   : 0;
    }

    // The largest squared angle between vertex (i, j)'s normal and its grid neighbours'.
    float neighbourAngle2(int i, int j, int nu, int nv) const {
        const int cols = nu + 1;
        const glm::vec3& n = sc_.n[std::size_t(j * cols + i)];
        float worst = 0;
        const int di[4] = {-1, 1, 0, 0}, dj[4] = {0, 0, -1, 1};
        for (int e = 0; e < 4; ++e) {
            const int a = i + di[e], b = j + dj[e];
            if (a < 0 || b < 0 || a > nu || b > nv) continue;
            const float c = std::clamp(glm::dot(n, sc_.n[std::size_t(b * cols + a)]), -1.0f, 1.0f);
            const float angle = std::acos(c);
            worst = std::max(worst, angle * angle);
        }
        return worst;
    }

    // The normals (or positions) of vertex (i, j)'s share of the grid: from half-way to the
    // previous neighbour to half-way to the next on each axis (one-sided at the grid's edges), in
    // the tangent plane. Of `field` (normals, or positions: then the spans are not projected).
    NormalFootprint footprint(int i, int j, int nu, int nv,
                              const std::vector<glm::vec3>& field) const {
        const int cols = nu + 1;
        auto at = [&](int a, int b) { return field[std::size_t(b * cols + a)]; };
        const glm::vec3 n = &field == &sc_.n ? at(i, j) : glm::vec3(0);
        const glm::vec3 du = 0.5f * (at(std::min(i + 1, nu), j) - at(std::max(i - 1, 0), j)) *
                             (nu > 0 && i > 0 && i < nu ? 1.0f : 2.0f);
        const glm::vec3 dv = 0.5f * (at(i, std::min(j + 1, nv)) - at(i, std::max(j - 1, 0))) *
                             (nv > 0 && j > 0 && j < nv ? 1.0f : 2.0f);
        NormalFootprint f;
        f.spanU = du - glm::dot(du, n) * n, f.spanV = dv - glm::dot(dv, n) * n;
        return f;
    }

    // Whether a moving micropolygon (pinhole) stays off the tile's samples all shutter long.
    // A straight path projects to a straight path, so its corners' positions at both ends
    // bound it; the margin covers rounding in the projections at the slice cuts.
    bool missesTile(const std::size_t (&c)[4]) const {
        constexpr float kMargin = 0.01f; // pixels
        float x0 = HUGE_VALF, y0 = HUGE_VALF, x1 = -HUGE_VALF, y1 = -HUGE_VALF;
        for (std::size_t k : c)
            for (const glm::vec3& r : {sc_.r0[k], sc_.r1[k]}) {
                if (!(r.z > cam_.nearDepth)) return false; // bound() clips it
                x0 = std::min(x0, r.x), x1 = std::max(x1, r.x);
                y0 = std::min(y0, r.y), y1 = std::max(y1, r.y);
            }
        // The tile's samples lie within [min, max + 1] on each axis.
        const deep::Box2i& t = tile_.pixels;
        return x1 + kMargin < float(t.min.x) || x0 - kMargin > float(t.max.x + 1) ||
               y1 + kMargin < float(t.min.y) || y0 - kMargin > float(t.max.y + 1);
    }

    // The bound of the micropolygon with corners c; false when it crosses the near plane.
    bool bound(const ObjectGeometry& g, const std::size_t (&c)[4], SliceBound& b) const {
        // A vertex moving linearly projects to a monotonic function of time (a ratio of linear
        // functions), so the bound of its positions at two times bounds it in between: per
        // time slice for moving micropolygons, which culls most samples before the exact test.
        const CameraModel& camera = mp_.camera_;
        b.cuts = g.moving ? slices_ : 0;
        const int cuts = b.cuts;
        float coc = 0;
        bool clipped = false;
        for (int t = 0; t <= cuts; ++t) {
            b.lo[t] = glm::vec2(HUGE_VALF), b.hi[t] = glm::vec2(-HUGE_VALF);
            for (std::size_t k : c) {
                const glm::vec3 rv =
                    t == 0      ? sc_.r0[k]
                    : t == cuts ? sc_.r1[k]
                                : sc_.rSlices[k * std::size_t(cuts - 1) + std::size_t(t - 1)];
                if (rv.z <= cam_.nearDepth) clipped = true;
                b.lo[t] = glm::min(b.lo[t], glm::vec2(rv)),
                b.hi[t] = glm::max(b.hi[t], glm::vec2(rv));
                if (lens_) coc = std::max(coc, camera.confusionRadiusPixels(rv.z));
            }
        }
        if (clipped) return false;
        for (int t = 0; t <= cuts; ++t) {
            b.lo[t] -= coc, b.hi[t] += coc;
            b.x0 = std::min(b.x0, b.lo[t].x), b.y0 = std::min(b.y0, b.lo[t].y),
            b.x1 = std::max(b.x1, b.hi[t].x), b.y1 = std::max(b.y1, b.hi[t].y);
        }
        return true;
    }

    // The camera samples of the tile's pixels under bound b that the micropolygon covers.
    void sample(const ObjectGeometry& g, const std::size_t (&c)[4], const SliceBound& b) {
        const deep::Box2i& tile = tile_.pixels;
        const int tileWidth = tile.max.x - tile.min.x + 1;
        const int px0 = std::max(tile.min.x, int(std::floor(b.x0))),
                  px1 = std::min(tile.max.x, int(std::floor(b.x1)));
        const int py0 = std::max(tile.min.y, int(std::floor(b.y0))),
                  py1 = std::min(tile.max.y, int(std::floor(b.y1)));
        if (px0 > px1 || py0 > py1) return;
        const int cuts = b.cuts;
        if (!cuts && lens_) {
            sampleByLensCell(g, c, b, px0, px1, py0, py1);
            return;
        }
        if (cuts) {
            // Per slice: its bound lies inside the whole one, and a pixel's samples lie within
            // [px, px + 1] x [py, py + 1], so these pixels and rays are every sample the whole
            // bound and the slice's bound both pass (pixel ceil(l) - 1 only when l is whole).
            const std::size_t rays = std::size_t(tile_.raysPerPixel);
            const int fine = kMaxSlices / cuts; // finest slices a slice
            for (int k = 0; k < cuts; ++k) {
                const glm::vec2 l = glm::min(b.lo[k], b.lo[k + 1]),
                                h = glm::max(b.hi[k], b.hi[k + 1]);
                const int sx0 = std::max(px0, int(std::ceil(l.x)) - 1),
                          sx1 = std::min(px1, int(std::floor(h.x)));
                const int sy0 = std::max(py0, int(std::ceil(l.y)) - 1),
                          sy1 = std::min(py1, int(std::floor(h.y)));
                for (int py = sy0; py <= sy1; ++py)
                    for (int px = sx0; px <= sx1; ++px) {
                        const std::size_t p =
                            std::size_t(py - tile.min.y) * std::size_t(tileWidth) +
                            std::size_t(px - tile.min.x);
                        const CameraSample* row = &tile_.samples[p * rays];
                        const std::uint32_t* start = &sc_.sliceStart[p * (kMaxSlices + 1)];
                        for (std::uint32_t i = start[k * fine]; i < start[(k + 1) * fine]; ++i) {
                            const CameraSample& s = row[sc_.sliceRays[p * rays + i]];
                            if (s.x < l.x || s.x > h.x || s.y < l.y || s.y > h.y) continue;
                            ++sc_.stats.sampleTests;
                            test(g, c, s, {px, py, s.mask});
                        }
                    }
            }
            return;
        }
        for (int py = py0; py <= py1; ++py)
            for (int px = px0; px <= px1; ++px) {
                const CameraSample* row =
                    &tile_.samples[(std::size_t(py - tile.min.y) * std::size_t(tileWidth) +
                                    std::size_t(px - tile.min.x)) *
                                   std::size_t(tile_.raysPerPixel)];
                for (int r = 0; r < tile_.raysPerPixel; ++r) {
                    const CameraSample& s = row[r];
                    if (s.x < b.x0 || s.x > b.x1 || s.y < b.y0 || s.y > b.y1) continue;
                    if (lens_ && !g.moving && missesAtLens(s)) continue;
                    if (cuts) {
                        const int k = std::min(cuts - 1, int(s.time * float(cuts)));
                        const glm::vec2 l = glm::min(b.lo[k], b.lo[k + 1]),
                                        h = glm::max(b.hi[k], b.hi[k + 1]);
                        if (s.x < l.x || s.x > h.x || s.y < l.y || s.y > h.y) continue;
                    }
                    ++sc_.stats.sampleTests;
                    test(g, c, s, {px, py, s.mask});
                }
            }
    }

    // Lens cell of a camera sample: its lens point on a kLensCells x kLensCells grid over
    // [-1, 1]^2.
    static int lensCellOf(const CameraSample& s) {
        auto axis = [](float v) {
            return int(std::clamp(std::floor((v + 1.0f) * (0.5f * float(kLensCells))), 0.0f,
                                  float(kLensCells - 1)));
        };
        return axis(s.lensY) * kLensCells + axis(s.lensX);
    }

    // The tile's rays grouped by lens cell, then by pixel in row order (counting sort, ray
    // order kept in a pixel), as copies of what the lens check reads (x, y, lens x, lens y) and
    // their index in the tile's samples: a cell's rays of a run of pixels along a row are one
    // contiguous run, read in order.
    void groupRaysByLensCell() {
        const std::size_t pixels = std::size_t(tile_.pixels.max.x - tile_.pixels.min.x + 1) *
                                   std::size_t(tile_.pixels.max.y - tile_.pixels.min.y + 1);
        const std::size_t rays = std::size_t(tile_.raysPerPixel);
        constexpr std::size_t cells = kLensCells * kLensCells;
        sc_.lensStart.assign(cells * pixels + 1, 0);
        for (std::vector<float>* v : {&sc_.lensX, &sc_.lensY, &sc_.lensLX, &sc_.lensLY})
            v->assign(pixels * rays + 4, 0.0f);
        sc_.lensAt.resize(pixels * rays);
        const CameraSample* samples = tile_.samples;
        for (std::size_t p = 0; p < pixels; ++p)
            for (std::size_t r = 0; r < rays; ++r)
                ++sc_.lensStart[std::size_t(lensCellOf(samples[p * rays + r])) * pixels + p + 1];
        for (std::size_t i = 0; i < cells * pixels; ++i) sc_.lensStart[i + 1] += sc_.lensStart[i];
        sc_.lensFill.assign(sc_.lensStart.begin(), sc_.lensStart.end() - 1);
        for (std::size_t p = 0; p < pixels; ++p)
            for (std::size_t r = 0; r < rays; ++r) {
                const CameraSample& c = samples[p * rays + r];
                const std::uint32_t at = sc_.lensFill[std::size_t(lensCellOf(c)) * pixels + p]++;
                sc_.lensX[at] = c.x, sc_.lensY[at] = c.y;
                sc_.lensLX[at] = c.lensX, sc_.lensLY[at] = c.lensY;
                sc_.lensAt[at] = std::uint32_t(p * rays + r);
            }
    }

    // A static micropolygon (sample() sends only those) seen through a lens: per lens cell, only
    // the pixels under the corners' box over the cell's lens points (a corner moves linearly
    // with the lens point, so the cell's four lens corners bound it; the cell and the box are
    // widened to cover rounding) and only their rays in the cell. Every sample missesAtLens()
    // passes lies in its cell's box, so the samples tested are the ones every ray of the bound
    // would give.
    void sampleByLensCell(const ObjectGeometry& g, const std::size_t (&c)[4], const SliceBound& b,
                          int px0, int px1, int py0, int py1) {
        const deep::Box2i& tile = tile_.pixels;
        const std::size_t tileWidth = std::size_t(tile.max.x - tile.min.x + 1);
        const std::size_t rays = std::size_t(tile_.raysPerPixel);
        const std::size_t pixels = tileWidth * std::size_t(tile.max.y - tile.min.y + 1);
        constexpr int cells = kLensCells * kLensCells;
        constexpr float kLensMargin = 1e-3f, kMargin = 0.02f; // lens units, pixels
        const float step = 2.0f / float(kLensCells);
        // A cell's box in x depends on its lens column only, in y on its row only: the pixel
        // range of each column and row once, then the cells where both are not empty.
        int colLo[kLensCells], colHi[kLensCells], rowLo[kLensCells], rowHi[kLensCells];
        for (int j = 0; j < kLensCells; ++j) {
            const float l0 = -1.0f + step * float(j) - kLensMargin,
                        l1 = l0 + step + 2 * kLensMargin;
            float x0 = HUGE_VALF, y0 = HUGE_VALF, x1 = -HUGE_VALF, y1 = -HUGE_VALF;
            for (const glm::vec3& r : lensCorner_) {
                x0 = std::min({x0, r.x + l0 * r.z, r.x + l1 * r.z});
                x1 = std::max({x1, r.x + l0 * r.z, r.x + l1 * r.z});
                y0 = std::min({y0, r.y - l0 * r.z, r.y - l1 * r.z});
                y1 = std::max({y1, r.y - l0 * r.z, r.y - l1 * r.z});
            }
            x0 -= kMargin, y0 -= kMargin, x1 += kMargin, y1 += kMargin;
            // A pixel's samples lie within [px, px + 1]: pixel ceil(x0) - 1 and on.
            colLo[j] = 1, colHi[j] = 0, rowLo[j] = 1, rowHi[j] = 0;
            if (x1 >= float(px0) && x0 <= float(px1 + 1)) {
                colLo[j] = std::max(px0, int(std::ceil(std::max(x0, float(px0)))) - 1);
                colHi[j] = std::min(px1, int(std::floor(std::min(x1, float(px1 + 1)))));
            }
            if (y1 >= float(py0) && y0 <= float(py1 + 1)) {
                rowLo[j] = std::max(py0, int(std::ceil(std::max(y0, float(py0)))) - 1);
                rowHi[j] = std::min(py1, int(std::floor(std::min(y1, float(py1 + 1)))));
            }
        }
        for (int k = 0; k < cells; ++k) {
            const int sx0 = colLo[k % kLensCells], sx1 = colHi[k % kLensCells];
            const int sy0 = rowLo[k / kLensCells], sy1 = rowHi[k / kLensCells];
            if (sx0 > sx1 || sy0 > sy1) continue;
            const std::uint32_t* start = &sc_.lensStart[std::size_t(k) * pixels];
            for (int py = sy0; py <= sy1; ++py) {
                const std::size_t rowBase = std::size_t(py - tile.min.y) * tileWidth;
                const std::uint32_t end = start[rowBase + std::size_t(sx1 - tile.min.x) + 1];
                // Four rays' bound and lens box checks at once; the ones that pass, in order.
                for (std::uint32_t i0 = start[rowBase + std::size_t(sx0 - tile.min.x)]; i0 < end;
                     i0 += 4) {
                    unsigned pass = passesLensBoxes4(b, i0);
                    if (end - i0 < 4) pass &= (1u << (end - i0)) - 1;
                    for (; pass; pass &= pass - 1) {
                        const std::uint32_t i = i0 + std::uint32_t(__builtin_ctz(pass));
                        if (missesAtLens(sc_.lensX[i], sc_.lensY[i], sc_.lensLX[i], sc_.lensLY[i]))
                            continue;
                        const std::uint32_t at = sc_.lensAt[i];
                        const int px = tile.min.x + int(at / rays - rowBase);
                        const CameraSample& s = tile_.samples[at];
                        ++sc_.stats.sampleTests;
                        test(g, c, s, {px, py, s.mask});
                    }
                }
            }
        }
    }

    // Bit j set when lens ray i0 + j lies in bound b and passes missesLensBox() (the same
    // float operations, four rays an instruction where SSE2 is there).
    unsigned passesLensBoxes4(const SliceBound& b, std::uint32_t i0) const {
#if defined(__SSE2__)
        constexpr float kMargin = 0.02f; // pixels, as in missesLensBox()
        const LensBox& l = lensBox_;
        const __m128 x = _mm_loadu_ps(&sc_.lensX[i0]), y = _mm_loadu_ps(&sc_.lensY[i0]);
        const __m128 lx = _mm_loadu_ps(&sc_.lensLX[i0]), ly = _mm_loadu_ps(&sc_.lensLY[i0]);
        const __m128 s0 = _mm_set1_ps(l.s0), s1 = _mm_set1_ps(l.s1), m = _mm_set1_ps(kMargin);
        const __m128 ax = _mm_mul_ps(lx, s0), bx = _mm_mul_ps(lx, s1);
        const __m128 ay = _mm_mul_ps(ly, s0), by = _mm_mul_ps(ly, s1);
        __m128 miss =
            _mm_or_ps(_mm_cmplt_ps(x, _mm_set1_ps(b.x0)), _mm_cmpgt_ps(x, _mm_set1_ps(b.x1)));
        miss = _mm_or_ps(miss, _mm_cmplt_ps(y, _mm_set1_ps(b.y0)));
        miss = _mm_or_ps(miss, _mm_cmpgt_ps(y, _mm_set1_ps(b.y1)));
        miss = _mm_or_ps(
            miss,
            _mm_cmplt_ps(x, _mm_sub_ps(_mm_add_ps(_mm_set1_ps(l.x0), _mm_min_ps(ax, bx)), m)));
        miss = _mm_or_ps(
            miss,
            _mm_cmpgt_ps(x, _mm_add_ps(_mm_add_ps(_mm_set1_ps(l.x1), _mm_max_ps(ax, bx)), m)));
        miss = _mm_or_ps(
            miss,
            _mm_cmplt_ps(y, _mm_sub_ps(_mm_sub_ps(_mm_set1_ps(l.y0), _mm_max_ps(ay, by)), m)));
        miss = _mm_or_ps(
            miss,
            _mm_cmpgt_ps(y, _mm_add_ps(_mm_sub_ps(_mm_set1_ps(l.y1), _mm_min_ps(ay, by)), m)));
        return unsigned(~_mm_movemask_ps(miss)) & 0xFu;
#else
        unsigned pass = 0;
        for (unsigned j = 0; j < 4; ++j) {
            const float x = sc_.lensX[i0 + j], y = sc_.lensY[i0 + j];
            const bool miss = (x < b.x0) | (x > b.x1) | (y < b.y0) | (y > b.y1) |
                              missesLensBox(x, y, sc_.lensLX[i0 + j], sc_.lensLY[i0 + j]);
            pass |= unsigned(!miss) << j;
        }
        return pass;
#endif
    }

    // Whether static micropolygon (lensCorner_) seen through sample s's lens point has its
    // corners all to one side of the sample: a corner seen from lens point L lands at its
    // pinhole position plus L times its shift (x right, y up the screen, so down the raster),
    // up to the rounding of the two ways of projecting, which kMargin covers. The bound of
    // bound() is this over every lens point, grown by the circle of confusion.
    bool missesAtLens(const CameraSample& s) const {
        return missesAtLens(s.x, s.y, s.lensX, s.lensY);
    }
    // A looser and cheaper form of missesAtLens(): the corners' box at the lens centre moved by
    // the least and the most of the corners' shifts (alike on a flat micropolygon).
    void setLensBox() {
        LensBox& l = lensBox_;
        l = {HUGE_VALF, -HUGE_VALF, HUGE_VALF, -HUGE_VALF, HUGE_VALF, -HUGE_VALF};
        for (const glm::vec3& r : lensCorner_) {
            l.x0 = std::min(l.x0, r.x), l.x1 = std::max(l.x1, r.x);
            l.y0 = std::min(l.y0, r.y), l.y1 = std::max(l.y1, r.y);
            l.s0 = std::min(l.s0, r.z), l.s1 = std::max(l.s1, r.z);
        }
    }
    bool missesLensBox(float sx, float sy, float lensX, float lensY) const {
        constexpr float kMargin = 0.02f; // pixels
        const LensBox& l = lensBox_;
        const float ax = lensX * l.s0, bx = lensX * l.s1, ay = lensY * l.s0, by = lensY * l.s1;
        return (sx < l.x0 + std::min(ax, bx) - kMargin) | (sx > l.x1 + std::max(ax, bx) + kMargin) |
               (sy < l.y0 - std::max(ay, by) - kMargin) | (sy > l.y1 - std::min(ay, by) + kMargin);
    }
    bool missesAtLens(float sx, float sy, float lensX, float lensY) const {
        constexpr float kMargin = 0.01f; // pixels
        float x0 = HUGE_VALF, y0 = HUGE_VALF, x1 = -HUGE_VALF, y1 = -HUGE_VALF;
        for (const glm::vec3& r : lensCorner_) {
            const float x = r.x + lensX * r.z, y = r.y - lensY * r.z;
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
        return (sx < x0 - kMargin) | (sx > x1 + kMargin) | (sy < y0 - kMargin) |
               (sy > y1 + kMargin);
    }

    // The exact test of camera sample s against the micropolygon's two triangles at the
    // sample's time and lens point; a hit interpolates depth (1/z), alpha, values and normal.
    void test(const ObjectGeometry& g, const std::size_t (&c)[4], const CameraSample& s,
              const SampleSite& at) {
        const CameraModel& camera = mp_.camera_;
        glm::vec3 q[4];
        if (!g.moving && !lens_) {
            for (int k = 0; k < 4; ++k) q[k] = sc_.r0[c[k]];
        } else if (!g.moving) { // project() at the sample's lens point, its lens-free part once
            for (int k = 0; k < 4; ++k) q[k] = camera.atLens(lensPoint_[k], s.lensX, s.lensY);
        } else {
            for (int k = 0; k < 4; ++k)
                q[k] = camera.project(g.moving ? glm::mix(sc_.p0[c[k]], sc_.p1[c[k]], s.time)
                                               : sc_.p0[c[k]],
                                      s.lensX, s.lensY);
        }
        const glm::vec2 sp(s.x, s.y);
        float w[3];
        std::size_t tri[3];
        const bool still = !g.moving && !lens_;
        TriangleSetup moved;
        if (!still) moved.set(glm::vec2(q[0]), glm::vec2(q[1]), glm::vec2(q[2]));
        if ((still ? still_[0] : moved).weights(sp, w)) {
            tri[0] = 0, tri[1] = 1, tri[2] = 2;
        } else {
            if (!still) moved.set(glm::vec2(q[0]), glm::vec2(q[2]), glm::vec2(q[3]));
            if (!(still ? still_[1] : moved).weights(sp, w)) return;
            tri[0] = 0, tri[1] = 2, tri[2] = 3;
        }
        const float invZ = w[0] / q[tri[0]].z + w[1] / q[tri[1]].z + w[2] / q[tri[2]].z;
        const float z = 1.0f / invZ;
        if (!(z >= cam_.nearDepth && z <= cam_.farDepth)) return;
        const int valueCount = int(sc_.hitValues.size());
        float alpha = 0;
        glm::vec3 normal(0);
        const float* vv[3];
        for (int k = 0; k < 3; ++k) {
            const std::size_t vtx = c[tri[k]];
            alpha += w[k] * sc_.alpha[vtx];
            vv[k] = &sc_.values[vtx * std::size_t(valueCount)];
            normal += w[k] * sc_.n[vtx];
        }
        // A channel at a time, summed from 0 in vertex order (a store a channel, not three).
        for (int ch = 0; ch < valueCount; ++ch) {
            float v = 0.0f;
            for (int k = 0; k < 3; ++k) v += w[k] * vv[k][ch];
            sc_.hitValues[std::size_t(ch)] = v;
        }
        if (const std::size_t lights = lightsPerSample()) addSpecular(g, c, tri, w, q, s, lights);
        SurfaceSample hit;
        hit.depth = z;
        hit.alpha = std::clamp(alpha, 0.0f, 1.0f);
        hit.values = sc_.hitValues.data();
        hit.normal = normal;
        out_.addSurface(at, g.object, hit);
        ++sc_.stats.hits;
    }

    // The lights' specular at camera sample s (SpecularFilter::PerSample), added to the hit's
    // values: position and normal interpolated perspective-correctly on the hit triangle (the
    // point the sample's ray meets; on a sphere, the sphere's own point and normal), each
    // light's visibility from the vertices.
    void addSpecular(const ObjectGeometry& g, const std::size_t (&c)[4],
                     const std::size_t (&tri)[3], const float (&w)[3], const glm::vec3 (&q)[4],
                     const CameraSample& s, std::size_t lights) {
        float pw[3], sum = 0;
        for (int k = 0; k < 3; ++k) sum += pw[k] = w[k] / q[tri[k]].z;
        glm::vec3 position(0), normal(0);
        float* visibility = sc_.sampleVisibility.data();
        std::fill(visibility, visibility + lights, 0.0f);
        for (int k = 0; k < 3; ++k) {
            const std::size_t vtx = c[tri[k]];
            const float a = pw[k] / sum;
            position += a * (g.moving ? glm::mix(sc_.p0[vtx], sc_.p1[vtx], s.time) : sc_.p0[vtx]);
            normal += a * sc_.n[vtx];
            const float* v = &sc_.visibility[vtx * lights];
            for (std::size_t i = 0; i < lights; ++i) visibility[i] += a * v[i];
        }
        const Ray ray = mp_.camera_.ray(s.x, s.y, s.lensX, s.lensY);
        const glm::vec3 toCamera = -glm::normalize(ray.direction);
        if (g.kind == ShapeKind::Sphere) {
            // Where the sample's ray meets the sphere itself (the root nearer the facet's point),
            // with its exact normal, as ray mode shades it: an interpolated normal bends the
            // map from pixels to normals, which a lobe narrower than a facet feels (about 7% of
            // the chrome ball's highlight at rate 1).
            const glm::vec3 centre = glm::mix(g.centre[0], g.centre[1], g.moving ? s.time : 0.0f);
            const float radius = glm::mix(g.radius[0], g.radius[1], g.moving ? s.time : 0.0f);
            // Along the ray from the facet's point (t small), the discriminant from the ray's
            // distance to the centre: no cancellation of large terms for a distant sphere.
            const glm::vec3 d = glm::normalize(ray.direction), oc = position - centre;
            const float b = glm::dot(oc, d);
            const glm::vec3 across = oc - b * d;
            const float disc = radius * radius - glm::dot(across, across);
            if (disc >= 0) {
                const float root = std::sqrt(disc), t0 = -b - root, t1 = -b + root;
                position += d * (std::abs(t0) <= std::abs(t1) ? t0 : t1);
                normal = position - centre;
            }
        }
        const float length = glm::length(normal);
        if (!(length > 0)) return;
        ShadingPoint sp{position, normal / length, toCamera, g.object};
        sp.time = s.time;
        shading_.shader->addLightSpecular(sp, visibility, sc_.hitValues.data());
    }

    const MicropolygonRenderer& mp_;
    const Camera& cam_;
    const MicropolygonTile& tile_;
    const VertexShading& shading_;
    Scratch& sc_;
    TileSamples& out_;
    const bool lens_;
    int slices_ = 1;          // the diced grid's time slices, when it moves
    TriangleSetup still_[2];  // a static micropolygon's triangles (pinhole)
    glm::vec3 lensCorner_[4]; // with a lens: raster x, y at the lens centre and the lens shift
    CameraModel::LensPoint lensPoint_[4]; // with a lens: the corners' project() before the lens
    struct LensBox {
        float x0, x1, y0, y1, s0, s1; // the corners' box at the lens centre, their shifts' range
    } lensBox_ = {};
};

void MicropolygonRenderer::renderTile(const MicropolygonTile& tile, const VertexShading& shading,
                                      Scratch& scratch, TileSamples& out) const {
    TileRun(*this, tile, shading, scratch, out).run();
}

} // namespace render
