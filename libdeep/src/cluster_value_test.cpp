// ClusterValues::groups against a plain reference (per subpixel the list of members covering it;
// equal lists form a group; groups ordered by the hash of their list, then their lowest
// subpixel: the order the stored mean sums in), for members with disjoint and with overlapping
// subpixels; and refineByValue's stored means of the clusters it keeps whole against sample().
#include "cluster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

using namespace deep;
using namespace deep::detail;

namespace {

HitLayout rgba() {
    HitLayout l;
    l.alphaCount = 1;
    l.valueAlpha = {0, 0, 0};
    l.alphaType = {ChannelType::Float};
    l.valueType = {ChannelType::Float, ChannelType::Float, ChannelType::Float};
    return l;
}

// n log samples at increasing depths, random alpha and colour.
OrderedHits makeHits(const HitLayout& layout, const GroupPlan& plan, std::size_t n,
                     std::mt19937_64& rng) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    OrderedHits h;
    h.kernel.reset(plan, n);
    for (std::size_t p = 0; p < n; ++p) {
        h.hit.push_back(std::uint32_t(p));
        h.mask.push_back(kMaskFull);
        h.legacy.push_back(0);
        const float z = 1.0f + 0.01f * float(p);
        h.zf.push_back(z);
        h.zb.push_back(z + 0.5f);
        h.flags.push_back(kFlagsNone);
        h.id.push_back(kNoId);
        for (int k = 0; k < 3; ++k) h.normal.push_back(0.0f);
        const float a = 0.05f + 0.5f * u(rng);
        h.alpha.push_back(a);
        for (int k = 0; k < 3; ++k) h.value.push_back(a * u(rng));
    }
    for (std::size_t p = 0; p < n; ++p)
        h.kernel.set(plan, p, h.zf[p], h.zb[p], h.flags[p], &h.alpha[p], &h.value[3 * p], false);
    (void)layout;
    return h;
}

struct RefGroup {
    Mask mask = 0;
    std::vector<std::uint32_t> members; // indices into the member array
    std::uint64_t hash = 0;
};

std::vector<RefGroup> referenceGroups(const std::vector<Member>& members) {
    std::map<std::vector<std::uint32_t>, Mask> byList;
    for (int s = 0; s < 64; ++s) {
        std::vector<std::uint32_t> list;
        for (std::uint32_t k = 0; k < members.size(); ++k)
            if ((members[k].mask >> s) & 1u) list.push_back(k);
        if (!list.empty()) byList[list] |= Mask(1) << s;
    }
    std::vector<RefGroup> out;
    for (const auto& [list, mask] : byList) {
        RefGroup g;
        g.mask = mask;
        g.members = list;
        g.hash = 0xCBF29CE484222325ULL;
        for (std::uint32_t k : list) g.hash = (g.hash ^ k) * 0x100000001B3ULL;
        out.push_back(g);
    }
    std::sort(out.begin(), out.end(), [](const RefGroup& a, const RefGroup& b) {
        return a.hash != b.hash ? a.hash < b.hash
                                : __builtin_ctzll(a.mask) < __builtin_ctzll(b.mask);
    });
    return out;
}

void expectGroups(ClusterValues& values, const OrderedHits& hits,
                  const std::vector<Member>& members) {
    values.groups(hits, members.data(), members.size());
    const std::vector<RefGroup> ref = referenceGroups(members);
    ASSERT_EQ(values.groupCount(), ref.size());
    for (std::size_t g = 0; g < ref.size(); ++g) {
        ASSERT_EQ(values.groupMask(g), ref[g].mask) << "group " << g;
        double want[4];
        std::vector<std::uint32_t> index;
        for (std::uint32_t k : ref[g].members) index.push_back(members[k].position);
        if (index.size() == 1) {
            want[0] = hits.alpha[index[0]];
            for (int c = 0; c < 3; ++c) want[1 + c] = hits.value[3 * index[0] + std::size_t(c)];
        } else {
            values.composite(hits.kernel, index.data(), index.size(), want);
        }
        for (int c = 0; c < 4; ++c) EXPECT_EQ(values.groupValue(g)[c], want[c]) << g << " " << c;
    }
}

// n members at positions `first`, `first` + 1, ...; subpixel s goes to member owner[s] (-1: none).
std::vector<Member> disjointMembers(std::size_t n, std::uint32_t first,
                                    const std::vector<int>& owner) {
    std::vector<Member> m(n);
    for (std::size_t k = 0; k < n; ++k) m[k] = {first + std::uint32_t(k), 0};
    for (int s = 0; s < 64; ++s)
        if (owner[std::size_t(s)] >= 0) m[std::size_t(owner[std::size_t(s)])].mask |= Mask(1) << s;
    return m;
}

} // namespace

TEST(ClusterValues, DisjointMembersGroupAsTheReference) {
    const HitLayout layout = rgba();
    const GroupPlan plan(layout);
    ClusterValues values(layout, plan);
    std::mt19937_64 rng(3);
    const OrderedHits hits = makeHits(layout, plan, 100, rng);
    for (std::size_t n : {1u, 2u, 7u, 30u, 55u, 63u, 64u, 65u, 90u}) {
        std::vector<int> owner(64);
        for (int s = 0; s < 64; ++s) // every member some subpixel while n <= 64, some none
            owner[std::size_t(s)] = s < int(n) ? s : int(rng() % (n + 1)) - 1;
        std::shuffle(owner.begin(), owner.end(), rng);
        SCOPED_TRACE(n);
        expectGroups(values, hits, disjointMembers(n, std::uint32_t(100 - n), owner));
    }
}

TEST(ClusterValues, OverlappingMembersGroupAsTheReference) {
    const HitLayout layout = rgba();
    const GroupPlan plan(layout);
    ClusterValues values(layout, plan);
    std::mt19937_64 rng(4);
    const OrderedHits hits = makeHits(layout, plan, 80, rng);
    for (std::size_t n : {2u, 5u, 20u, 80u}) {
        std::vector<Member> m(n);
        for (std::size_t k = 0; k < n; ++k) {
            // A few broad masks among narrow ones: groups of one member and of several.
            const Mask mask = k % 4 == 0 ? rng() : Mask(1) << (rng() % 64);
            m[k] = {std::uint32_t(k), mask};
        }
        SCOPED_TRACE(n);
        expectGroups(values, hits, m);
    }
}

TEST(ClusterValues, RefinementsMeansAreTheSamplesOwn) {
    const HitLayout layout = rgba();
    const GroupPlan plan(layout);
    ClusterValues values(layout, plan);
    std::mt19937_64 rng(5);
    OrderedHits hits = makeHits(layout, plan, 60, rng);
    // The second cluster's hits in two families of colour: a tight tolerance splits it in two.
    for (std::uint32_t p = 20; p < 40; ++p) {
        hits.alpha[p] = 0.3f;
        for (int k = 0; k < 3; ++k)
            hits.value[3 * p + std::size_t(k)] = (p % 2 ? 0.2f : 0.05f) + 0.001f * float(p % 5);
        hits.kernel.set(plan, p, hits.zf[p], hits.zb[p], hits.flags[p], &hits.alpha[p],
                        &hits.value[3 * p], false);
    }
    // Three clusters of 20 members: disjoint single subpixels, disjoint pairs, overlapping.
    ClusterList in;
    for (std::uint32_t c = 0; c < 3; ++c) {
        in.clusters.push_back({std::uint32_t(in.pool.size()), 20, kFlagsNone});
        for (std::uint32_t k = 0; k < 20; ++k) {
            const Mask mask = c == 0   ? Mask(1) << k
                              : c == 1 ? Mask(3) << (2 * k)
                                       : Mask(0xFF) << (k % 8) * 8 | Mask(1) << k;
            in.pool.push_back({20 * c + k, mask});
        }
    }
    CollapseOptions options;
    RefineScratch scratch;
    ClusterList out;
    SampleTable table, direct;
    for (SampleTable* t : {&table, &direct}) {
        t->alphaCount = 1;
        t->valueCount = 3;
    }
    std::size_t withMean = 0, without = 0, parts = 0;
    for (float tol : {1.0f, 0.02f}) { // everything kept whole; some clusters split
        options.colorTolerance = tol;
        options.alphaTolerance = tol;
        refineByValue(hits, options, layout, values, in, out, scratch);
        ASSERT_EQ(scratch.hasMean.size(), out.clusters.size());
        table.resize(out.clusters.size());
        direct.resize(out.clusters.size());
        for (std::size_t c = 0; c < out.clusters.size(); ++c) {
            const ClusterList::Entry& e = out.clusters[c];
            const float* mean = scratch.meanOf(c, layout.outputCount());
            if (!mean) {
                ++without;
                parts += e.count == 10; // half the second cluster
                continue;
            }
            ++withMean;
            values.sample(hits, out.members(c), e.count, e.flags, table, c, mean);
            values.sample(hits, out.members(c), e.count, e.flags, direct, c);
            EXPECT_EQ(*table.alphaAt(c), *direct.alphaAt(c)) << tol << " " << c;
            for (int k = 0; k < 3; ++k)
                EXPECT_EQ(table.valueAt(c)[k], direct.valueAt(c)[k]) << tol << " " << c;
        }
        if (tol == 1.0f) EXPECT_EQ(withMean, 3u);
    }
    EXPECT_EQ(parts, 2u); // the tight tolerance split the second cluster: no mean for its parts
}
