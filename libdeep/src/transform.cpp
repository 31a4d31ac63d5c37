// transform(): output driven. For each output pixel, map its subpixels' sample points back into
// the input, note for every input pixel reached which input subpixel each point lands in, then
// turn each sample of those input pixels into fragments (mask per coverage level). Fragments are
// recorded as (source sample, mask, flags) per block of rows; the values are copied at the end.
#include <deep/deep_state.h>
#include <deep/error.h>
#include <deep/image_builder.h>
#include <deep/transform.h>

#include "op_support.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace deep {

Affine2D Affine2D::translate(double tx, double ty) {
    return {1, 0, tx, 0, 1, ty};
}

Affine2D Affine2D::scale(double sx, double sy, double cx, double cy) {
    return {sx, 0, cx - sx * cx, 0, sy, cy - sy * cy};
}

Affine2D Affine2D::rotate(double degrees, double cx, double cy) {
    double cs, sn;
    const double turns = degrees / 90.0;
    if (std::fabs(turns) < 1e15 && turns == std::floor(turns)) {
        static const double kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
        const int q = int(((long long)(turns) % 4 + 4) % 4);
        cs = kCos[q];
        sn = kSin[q];
    } else {
        const double r = degrees * (3.14159265358979323846 / 180.0);
        cs = std::cos(r);
        sn = std::sin(r);
    }
    // Counter-clockwise on screen with y down: (1, 0) turns towards (0, -1).
    const Affine2D r{cs, sn, 0, -sn, cs, 0};
    return translate(cx, cy).after(r.after(translate(-cx, -cy)));
}

Affine2D Affine2D::after(const Affine2D& m) const {
    return {a * m.a + b * m.d, a * m.b + b * m.e, a * m.c + b * m.f + c,
            d * m.a + e * m.d, d * m.b + e * m.e, d * m.c + e * m.f + f};
}

Affine2D Affine2D::inverse() const {
    const double det = determinant();
    for (double v : {a, b, c, d, e, f})
        if (!std::isfinite(v)) throw Error("transform: the matrix has a non-finite entry");
    if (det == 0.0 || !std::isfinite(det) || !std::isfinite(1.0 / det))
        throw Error("transform: the matrix is singular (determinant " + std::to_string(det) + ")");
    // Exact for translations and for the 0 / +-1 matrices of quarter turns.
    const double ia = e / det, ib = -b / det, id = -d / det, ie = a / det;
    return {ia, ib, -(ia * c + ib * f), id, ie, -(id * c + ie * f)};
}

TransformFilter parseTransformFilter(const std::string& name) {
    if (name == "nearest") return TransformFilter::Nearest;
    if (name == "box") return TransformFilter::Box;
    throw Error("unknown transform filter '" + name + "' (use nearest or box)");
}

const char* toString(TransformFilter f) {
    return f == TransformFilter::Box ? "box" : "nearest";
}

Box2i transformedWindow(const Box2i& w, const Affine2D& m) {
    if (w.isEmpty()) return Box2i();
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    for (int cy = 0; cy < 2; ++cy)
        for (int cx = 0; cx < 2; ++cx) {
            const double x = cx ? w.max.x + 1.0 : double(w.min.x);
            const double y = cy ? w.max.y + 1.0 : double(w.min.y);
            const double u = m.a * x + m.b * y + m.c, v = m.d * x + m.e * y + m.f;
            x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, v), y1 = std::max(y1, v);
        }
    // A pixel that the window only grazes (rounding) holds no subpixel point of it.
    const double eps = 1e-9;
    const double lim = 1 << 30;
    if (!(std::fabs(x0) < lim && std::fabs(x1) < lim && std::fabs(y0) < lim && std::fabs(y1) < lim))
        throw Error("transform: the output window is out of range");
    return Box2i(Imath::V2i(int(std::floor(x0 + eps)), int(std::floor(y0 + eps))),
                 Imath::V2i(int(std::ceil(x1 - eps)) - 1, int(std::ceil(y1 - eps)) - 1));
}

namespace {

// One output sample: which input sample, with what mask and flags.
struct Frag {
    std::size_t src;
    Mask mask;
    Flags flags;
    bool legacy; // every input sample it came from had mask 0
};

// What the points of one output subpixel found in one input pixel: c points in input subpixel b.
struct Entry {
    std::uint8_t o, b;
    std::uint16_t c;
};

struct Slot {
    std::size_t pixel;
    std::vector<Entry> entries;
    std::array<std::uint16_t, 64> total; // points of each output subpixel landing in this pixel
    const Slot* shared = nullptr;        // translations: entries and totals of the shared table
    const Slot& data() const { return shared ? *shared : *this; }
};

// A translation maps every output pixel's points the same way: what one pixel's points see, as
// input pixel offsets, is computed once.
struct TableSlot {
    int dx, dy;
    Slot slot;
};

struct Scratch {
    std::vector<std::size_t> sources; // the input sample of each output sample of the block
    std::vector<Slot> slots;
    std::size_t used = 0;
    std::vector<std::uint32_t> order;
    struct Cur {
        std::uint32_t slot;
        std::uint8_t b;
        std::uint16_t c;
    };
    std::vector<Cur> cur;
    std::array<std::uint16_t, 64> hits;
    std::vector<Mask> levelMask;
    std::vector<int> levels;
    std::vector<Frag> pixel;
};

// NaN last, so that sorting has a strict weak order.
inline float sortKey(float z) {
    return std::isnan(z) ? std::numeric_limits<float>::infinity() : z;
}

class Transformer {
public:
    Transformer(const DeepImage& in, const Affine2D& inv, const TransformOptions& o)
        : in_(in), inv_(inv), k_(o.filter == TransformFilter::Box ? o.boxPoints : 1),
          levels_(k_ * k_) {
        if (inv.a == 1 && inv.b == 0 && inv.d == 0 && inv.e == 1) buildTable();
        for (int c = 0; c < in.channelCount(); ++c) {
            if (in.channels()[std::size_t(c)].type == ChannelType::Uint)
                uints_.push_back(in.uintData(c));
            else
                floats_.push_back(in.channelData(c));
        }
    }

    // `changed`: set when a fragment has a mask or flags its input sample did not have.
    void pixel(int x, int y, Scratch& s, SampleBlock& out, bool& changed) {
        s.pixel.clear();
        if (gather(x, y, s)) emit(s);
        // Depth, mask and flags now; the channel values, column by column, in copyValues().
        for (const Frag& f : s.pixel) {
            out.zFront.push_back(in_.zFront()[f.src]);
            out.zBack.push_back(in_.zBack()[f.src]);
            out.masks.push_back(f.mask);
            out.flags.push_back(f.flags);
            s.sources.push_back(f.src);
            changed = changed || f.mask != kMaskEmpty || f.flags != in_.flags()[f.src];
        }
        out.endPixel();
    }

    // The channel values of the block's samples, from their input samples `sources`.
    void copyValues(const std::vector<std::size_t>& sources, SampleBlock& out) const {
        const std::size_t n = sources.size();
        for (int c = 0; c < in_.channelCount(); ++c) {
            if (in_.channels()[std::size_t(c)].type == ChannelType::Uint) {
                std::vector<std::uint32_t>& dst = out.uintValues[std::size_t(c)];
                const std::uint32_t* src = in_.uintData(c);
                dst.resize(n);
                for (std::size_t i = 0; i < n; ++i) dst[i] = src[sources[i]];
            } else {
                std::vector<float>& dst = out.floatValues[std::size_t(c)];
                const float* src = in_.channelData(c);
                dst.resize(n);
                for (std::size_t i = 0; i < n; ++i)
                    std::memcpy(&dst[i], src + sources[i], sizeof(float));
            }
        }
    }

private:
    // Fills s.slots[0..used) with what the points of output pixel (x, y) see. False if nothing.
    bool gather(int x, int y, Scratch& s) {
        s.used = 0;
        if (!table_.empty()) {
            const Box2i& dw = in_.dataWindow();
            for (const TableSlot& t : table_) {
                const int ix = x + t.dx, iy = y + t.dy;
                if (ix < dw.min.x || ix > dw.max.x || iy < dw.min.y || iy > dw.max.y) continue;
                const std::size_t p = in_.pixelIndex(ix, iy);
                if (in_.sampleCount(p) == 0) continue;
                if (s.used == s.slots.size()) s.slots.emplace_back();
                s.slots[s.used].pixel = p;
                s.slots[s.used++].shared = &t.slot;
            }
            return s.used > 0;
        }
        if (!anySamplesUnder(x, y)) return false;
        const Box2i& dw = in_.dataWindow();
        for (int o = 0; o < kSubpixelCount; ++o) {
            const int sx = o & 7, row = 7 - (o >> 3); // row counted from the top of the pixel
            s.cur.clear();
            for (int jy = 0; jy < k_; ++jy)
                for (int jx = 0; jx < k_; ++jx) {
                    const double px = x + (sx + (jx + 0.5) / k_) / 8.0;
                    const double py = y + (row + (jy + 0.5) / k_) / 8.0;
                    const double u = inv_.a * px + inv_.b * py + inv_.c;
                    const double v = inv_.d * px + inv_.e * py + inv_.f;
                    const double fu = std::floor(u), fv = std::floor(v);
                    if (!(fu >= dw.min.x && fu <= dw.max.x && fv >= dw.min.y && fv <= dw.max.y))
                        continue;
                    const std::size_t p = in_.pixelIndex(int(fu), int(fv));
                    if (in_.sampleCount(p) == 0) continue;
                    const int isx = std::min(7, int((u - fu) * 8.0));
                    const int irow = std::min(7, int((v - fv) * 8.0));
                    const std::uint8_t b = std::uint8_t(subpixelIndex(isx, 7 - irow));
                    const std::uint32_t slot = slotOf(p, s);
                    auto it = std::find_if(s.cur.begin(), s.cur.end(), [&](const Scratch::Cur& e) {
                        return e.slot == slot && e.b == b;
                    });
                    if (it == s.cur.end())
                        s.cur.push_back({slot, b, 1});
                    else
                        ++it->c;
                }
            for (const Scratch::Cur& e : s.cur) {
                Slot& sl = s.slots[e.slot];
                sl.entries.push_back({std::uint8_t(o), e.b, e.c});
                sl.total[std::size_t(o)] = std::uint16_t(sl.total[std::size_t(o)] + e.c);
            }
        }
        return s.used > 0;
    }

    // The points of output pixel (0, 0) under a translation, by input pixel offset.
    void buildTable() {
        for (int o = 0; o < kSubpixelCount; ++o) {
            const int sx = o & 7, row = 7 - (o >> 3);
            for (int jy = 0; jy < k_; ++jy)
                for (int jx = 0; jx < k_; ++jx) {
                    const double u = (sx + (jx + 0.5) / k_) / 8.0 + inv_.c;
                    const double v = (row + (jy + 0.5) / k_) / 8.0 + inv_.f;
                    const double fu = std::floor(u), fv = std::floor(v);
                    const int isx = std::min(7, int((u - fu) * 8.0));
                    const int irow = std::min(7, int((v - fv) * 8.0));
                    const std::uint8_t b = std::uint8_t(subpixelIndex(isx, 7 - irow));
                    auto t = std::find_if(table_.begin(), table_.end(), [&](const TableSlot& e) {
                        return e.dx == int(fu) && e.dy == int(fv);
                    });
                    if (t == table_.end()) {
                        table_.push_back({int(fu), int(fv), {}});
                        t = table_.end() - 1;
                        t->slot.total.fill(0);
                    }
                    Slot& sl = t->slot;
                    ++sl.total[std::size_t(o)];
                    if (!sl.entries.empty() && sl.entries.back().o == o && sl.entries.back().b == b)
                        ++sl.entries.back().c;
                    else {
                        auto e = std::find_if(sl.entries.begin(), sl.entries.end(),
                                              [&](const Entry& x) { return x.o == o && x.b == b; });
                        if (e == sl.entries.end())
                            sl.entries.push_back({std::uint8_t(o), b, 1});
                        else
                            ++e->c;
                    }
                }
        }
    }

    // Cheap test: do the input pixels under the output pixel's corners hold any sample?
    bool anySamplesUnder(int x, int y) const {
        double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
        for (int cy = 0; cy < 2; ++cy)
            for (int cx = 0; cx < 2; ++cx) {
                const double px = x + cx, py = y + cy;
                const double u = inv_.a * px + inv_.b * py + inv_.c,
                             v = inv_.d * px + inv_.e * py + inv_.f;
                u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v),
                v1 = std::max(v1, v);
            }
        const Box2i& dw = in_.dataWindow();
        // Compared as doubles first: a strong minification maps far outside int range.
        if (!(u1 >= dw.min.x && u0 < dw.max.x + 1.0 && v1 >= dw.min.y && v0 < dw.max.y + 1.0))
            return false;
        const int ix0 = int(std::max(double(dw.min.x), std::floor(u0)));
        const int ix1 = int(std::min(double(dw.max.x), std::floor(u1)));
        const int iy0 = int(std::max(double(dw.min.y), std::floor(v0)));
        const int iy1 = int(std::min(double(dw.max.y), std::floor(v1)));
        for (int iy = iy0; iy <= iy1; ++iy) {
            if (ix0 > ix1) break;
            const std::size_t p0 = in_.pixelIndex(ix0, iy), p1 = in_.pixelIndex(ix1, iy);
            if (in_.offsets()[p1 + 1] > in_.offsets()[p0]) return true;
        }
        return false;
    }

    std::uint32_t slotOf(std::size_t p, Scratch& s) const {
        for (std::size_t i = 0; i < s.used; ++i)
            if (s.slots[i].pixel == p) return std::uint32_t(i);
        if (s.used == s.slots.size()) s.slots.emplace_back();
        Slot& sl = s.slots[s.used];
        sl.pixel = p;
        sl.shared = nullptr;
        sl.entries.clear();
        sl.total.fill(0);
        return std::uint32_t(s.used++);
    }

    // Fragments of every sample of every slot, slots in input pixel order.
    void emit(Scratch& s) {
        s.order.resize(s.used);
        for (std::size_t i = 0; i < s.used; ++i) s.order[i] = std::uint32_t(i);
        std::sort(s.order.begin(), s.order.end(), [&](std::uint32_t a, std::uint32_t b) {
            return s.slots[a].pixel < s.slots[b].pixel;
        });
        s.levelMask.assign(std::size_t(levels_) + 1, 0);
        for (std::uint32_t si : s.order) {
            const Slot& sl = s.slots[si];
            const SampleRange r = in_.samples(sl.pixel);
            for (std::size_t k = r.begin; k < r.end(); ++k) fragments(k, sl, s);
        }
        if (s.used > 1) sortAndJoin(s);
    }

    void fragments(std::size_t k, const Slot& slot, Scratch& s) {
        const Slot& sl = slot.data();
        const Mask m = in_.masks()[k];
        if (coversWholePixel(m)) {
            s.hits = sl.total;
        } else {
            s.hits.fill(0);
            for (const Entry& e : sl.entries)
                if ((m >> e.b) & 1u) s.hits[e.o] = std::uint16_t(s.hits[e.o] + e.c);
        }
        Mask full = 0;
        s.levels.clear();
        for (int o = 0; o < kSubpixelCount; ++o) {
            const int h = s.hits[std::size_t(o)];
            if (h == 0) continue;
            const Mask bit = Mask(1) << o;
            if (h >= levels_) {
                full |= bit;
            } else {
                if (!s.levelMask[std::size_t(h)]) s.levels.push_back(h);
                s.levelMask[std::size_t(h)] |= bit;
            }
        }
        const Flags f = in_.flags()[k];
        const bool legacy = m == kMaskEmpty;
        if (full)
            s.pixel.push_back({k, full == kMaskFull && legacy ? kMaskEmpty : full, f, legacy});
        std::sort(s.levels.begin(), s.levels.end());
        for (int h : s.levels) {
            s.pixel.push_back({k, s.levelMask[std::size_t(h)], partialFlags(f, h), legacy});
            s.levelMask[std::size_t(h)] = 0;
        }
    }

    // Flags of a fragment covering h of levels_ points of a subpixel.
    Flags partialFlags(Flags f, int h) const {
        int n;
        if (isAdditive(f) && partialCount(f) > 0)
            n = std::max(1, (partialCount(f) * h + levels_ / 2) / levels_);
        else
            n = 256 / levels_ * h;
        return withPartialCount(f | kFlagAdditive, n);
    }

    bool sameValues(std::size_t i, std::size_t j) const {
        auto same = [](const float* a, std::size_t x, std::size_t y) {
            return std::memcmp(a + x, a + y, sizeof(float)) == 0;
        };
        if (!same(in_.zFront(), i, j) || !same(in_.zBack(), i, j)) return false;
        for (const float* p : floats_)
            if (!same(p, i, j)) return false;
        for (const std::uint32_t* p : uints_)
            if (p[i] != p[j]) return false;
        return true;
    }

    // Several input pixels feed this one: order by depth, join identical fragments.
    void sortAndJoin(Scratch& s) {
        const float* zf = in_.zFront();
        const float* zb = in_.zBack();
        std::stable_sort(s.pixel.begin(), s.pixel.end(), [&](const Frag& a, const Frag& b) {
            const float fa = sortKey(zf[a.src]), fb = sortKey(zf[b.src]);
            return fa < fb || (fa == fb && sortKey(zb[a.src]) < sortKey(zb[b.src]));
        });
        std::size_t w = 0;
        for (std::size_t i = 0; i < s.pixel.size(); ++i) {
            Frag cur = s.pixel[i];
            if (cur.mask == kMaskEmpty && cur.legacy) { // whole pixel: nothing to join
                s.pixel[w++] = cur;
                continue;
            }
            bool joined = false;
            // Candidates share Z and ZBack, so they sit just before, in the same run.
            for (std::size_t j = w; j-- > 0;) {
                Frag& prev = s.pixel[j];
                if (sortKey(zf[prev.src]) != sortKey(zf[cur.src]) ||
                    sortKey(zb[prev.src]) != sortKey(zb[cur.src]))
                    break;
                if (prev.flags != cur.flags || (effectiveMask(prev.mask) & cur.mask) ||
                    !sameValues(prev.src, cur.src))
                    continue;
                prev.mask |= cur.mask;
                prev.legacy = prev.legacy && cur.legacy;
                if (prev.mask == kMaskFull && prev.legacy) prev.mask = kMaskEmpty;
                joined = true;
                break;
            }
            if (!joined) s.pixel[w++] = cur;
        }
        s.pixel.resize(w);
    }

    const DeepImage& in_;
    Affine2D inv_;
    int k_, levels_;
    std::vector<const float*> floats_;
    std::vector<const std::uint32_t*> uints_;
    std::vector<TableSlot> table_;
};

} // namespace

DeepImage transform(const DeepImage& image, const Affine2D& m, const TransformOptions& options) {
    const int k = options.boxPoints;
    if (options.filter == TransformFilter::Box &&
        !(k == 1 || k == 2 || k == 4 || k == 8 || k == 16))
        throw Error("transform: box points per side must be 1, 2, 4, 8 or 16, not " +
                    std::to_string(k));
    const Affine2D inv = m.inverse();
    const Box2i window = transformedWindow(image.dataWindow(), m);
    if (image.pixelCount() == 0) return detail::emptyLike(image, Box2i());
    const std::uint64_t area = std::uint64_t(window.max.x - window.min.x + 1) *
                               std::uint64_t(window.max.y - window.min.y + 1);
    if (area > options.maxPixels)
        throw Error("transform: the output would have " + std::to_string(area) +
                    " pixels, more than the limit of " + std::to_string(options.maxPixels));

    const int width = window.max.x - window.min.x + 1;
    Transformer worker(image, inv, options);
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::enumerable_thread_specific<char> changed(0);
    const BuildOptions build{4, options.threads, options.progress, "transform"};
    DeepImage out = buildImage(
        detail::emptyLike(image, window),
        [&](int y0, int y1, SampleBlock& blk) {
            Scratch& s = scratch.local();
            s.sources.clear();
            bool any = false;
            for (int y = y0; y < y1; ++y)
                for (int x = 0; x < width; ++x) worker.pixel(window.min.x + x, y, s, blk, any);
            worker.copyValues(s.sources, blk);
            if (any) changed.local() = 1;
        },
        build);
    // A legacy image stays legacy unless a mask or a partial-coverage flag appeared.
    bool masks = image.hasMasks();
    for (char c : changed) masks = masks || c;
    out.setHasMasks(masks);
    out.setState(measureState(out, {options.threads, {}}).state);
    return out;
}

} // namespace deep
