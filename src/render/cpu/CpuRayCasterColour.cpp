// CpuRayCasterColour.cpp — the CPU ray caster for colour and multi-channel volumes (Channels.h):
// the GL shader's kRaycastColourFragment (Shaders.h) in C++, a scalar loop over C interleaved
// channels. Rgb / Rgba march once, sampling every colour channel at each plane; Multichannel
// marches once per visible channel, each classified by its own TF, and combines the pictures
// (Additive: sum clamped to 1; Max: largest per component). This loop is the reference the
// Highway loop (CpuRayCasterSimdColour.cpp) is tested against; it does not skip empty space.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <optional>

#include "CpuRayCasterColour.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/CellVisibility.h"
#include "voxwall/render/cpu/CpuRayCaster.h"

namespace voxwall::render {

namespace {

using namespace cpu;

/// Rgb / Rgba: one march over the colour channels; premultiplied RGBA.
template <class T, bool kLinear, Mode kMode, bool kRgba>
glm::vec4 castColour(const Pass& P, ColourWindow cw, const Voxels<T>& vol, const Ray& ray,
                     uint64_t& samples) {
    if (!ray.hits()) return glm::vec4(0.0f);
    const RayContext& c = P.c;
    constexpr int n = kRgba ? 4 : 3;
    March m(c, ray);
    const float lenUnits = ray.step(c) / c.opacityUnit;
    const bool corrected = c.s.lutStep > 0;
    const Lut lut{P.lut.data()};
    const glm::vec3 texO = ray.o * c.texA + c.texB, texD = ray.d * c.texA;
    glm::vec4 acc(0.0f);
    float best[4] = {0, 0, 0, 0};
    float yMax = 0, tPrev = -1, yPrev = 0;
    int taken = 0;
    for (int guard = 0; m.k <= m.kEnd && guard < 65536; ++guard, ++m.k) {
        const float t = m.t(c, m.k);
        float v[4];
        vol.template sample<kLinear>(texO + t * texD, 0, n, v);
        ++taken;
        const float y = kLumR * v[0] + kLumG * v[1] + kLumB * v[2];
        if constexpr (kMode == Mode::Composite) {
            float a;
            if constexpr (kRgba) {
                a = cw(v[3]);
                if (a > 0) a = correctAlpha(a, lenUnits);
            } else {
                a = lut(y * c.vScale + c.vOffset).a;
                if (a > 0 && !corrected) a = correctAlpha(a, lenUnits);
            }
            if (a > 0) {
                const glm::vec3 rgb(cw(v[0]), cw(v[1]), cw(v[2]));
                acc += (1.0f - acc.a) * glm::vec4(rgb * a, a);
                if (acc.a >= c.opaque) break;
            }
        } else if constexpr (kMode == Mode::Mip) {
            if (y > yMax) {
                yMax = y;
                std::copy(v, v + n, best);
            }
        } else {
            if (y >= c.isoRaw) {
                const float th = isoCrossing(tPrev, yPrev, t, y, c.isoRaw);
                acc = colourIsoHit(c, cw, vol, texO + th * texD, ray.d);
                break;
            }
        }
        tPrev = t;
        yPrev = y;
    }
    samples += uint64_t(taken);
    if constexpr (kMode == Mode::Mip) acc = colourMip(P, cw, kRgba, best, yMax);
    return acc;
}

/// Multichannel: every pass's channel marched as a grey volume with its own TF (castRay without
/// skipping, one pow() per sample in perspective), all in one walk down the ray so that each
/// sample position's trilinear weights serve every channel; each channel stops on its own
/// (early termination, its iso crossing) as its own march would. The pictures are combined:
/// additive (sum clamped to 1) or max; premultiplied RGBA.
template <class T, bool kLinear, Mode kMode>
glm::vec4 castChannels(const std::vector<Pass>& passes, int nch, bool additive,
                       const Voxels<T>& vol, const Ray& ray, uint64_t& samples) {
    if (!ray.hits()) return glm::vec4(0.0f);
    const RayContext& c = passes.front().c;  // the geometry is the same for every pass
    const int n = int(passes.size());
    March m(c, ray);
    const float lenUnits = ray.step(c) / c.opacityUnit;
    const bool corrected = c.s.lutStep > 0;
    const glm::vec3 texO = ray.o * c.texA + c.texB, texD = ray.d * c.texA;
    glm::vec4 acc[kMaxDrawnChannels];
    float vMax[kMaxDrawnChannels], vPrev[kMaxDrawnChannels];
    bool done[kMaxDrawnChannels];
    for (int i = 0; i < n; ++i)
        acc[i] = glm::vec4(0.0f), vMax[i] = 0, vPrev[i] = 0, done[i] = false;
    int live = n;
    float tPrev = -1;
    uint64_t taken = 0;
    for (int guard = 0; m.k <= m.kEnd && guard < 65536 && live > 0; ++guard, ++m.k) {
        const float t = m.t(c, m.k);
        float v[kMaxDrawnChannels];
        vol.template sample<kLinear>(texO + t * texD, 0, nch, v);
        for (int i = 0; i < n; ++i) {
            if (done[i]) continue;
            const Pass& P = passes[size_t(i)];
            const float raw = v[P.channel];
            ++taken;
            if constexpr (kMode == Mode::Composite) {
                const glm::vec4 col = Lut{P.lut.data()}(raw * P.c.vScale + P.c.vOffset);
                if (col.a > 0) {
                    const float al = corrected ? col.a : correctAlpha(col.a, lenUnits);
                    acc[i] += (1.0f - acc[i].a) * glm::vec4(glm::vec3(col) * al, al);
                    if (acc[i].a >= c.opaque) done[i] = true, --live;
                }
            } else if constexpr (kMode == Mode::Mip) {
                vMax[i] = std::max(vMax[i], raw);
            } else {
                const float iso = P.c.isoRaw;
                if (raw >= iso) {
                    const float th = isoCrossing(tPrev, vPrev[i], t, raw, iso);
                    acc[i] = channelIsoHit<T, kLinear>(P, vol, texO + th * texD, ray.d);
                    done[i] = true, --live;
                }
            }
            vPrev[i] = raw;
        }
        tPrev = t;
    }
    samples += taken;
    if constexpr (kMode == Mode::Mip)
        for (int i = 0; i < n; ++i) acc[i] = channelMip(passes[size_t(i)], vMax[i]);
    return combineChannels(acc, n, additive);
}

/// Whether a cell of the frame may hold a visible sample: render's ColourCells, the rule GL
/// leaps by too, over the passes' sampling plans. Hidden channels are not passes: they never
/// make a cell visible. classId names all that decides it (ColourCells::id; the map is cached
/// for it).
struct ColourVisibility {
    ColourCells cells;

    ColourVisibility(const ColourFrame& frame, const ChannelSettings& cs, Mode m, SampleType type,
                     const std::vector<TransferFunction>& tfs)
        : cells(cs, m, drawn(frame, type, tfs)) {}
    static std::vector<ColourCells::Drawn> drawn(const ColourFrame& f, SampleType type,
                                                 const std::vector<TransferFunction>& tfs) {
        std::vector<ColourCells::Drawn> d;
        for (size_t i = 0; i < f.passes.size(); ++i)
            d.push_back(ColourCells::drawnOf(f.passes[i].c.s, type, tfs[i], f.passes[i].channel));
        return d;
    }
    bool operator()(const uint32_t* lo, const uint32_t* hi) const { return cells(lo, hi); }
    /// The map's key: what decides the classification, from the classifier itself.
    uint64_t classId() const { return cells.id(); }
};

}  // namespace

void CpuRayCaster::renderColour(const LevelPlacement& level, std::span<const std::byte> samples,
                                const glm::dmat4& objectToClip, const RenderParams& params,
                                FloatImage& target, CellMap* cells) {
    const ChannelSettings& cs = mChannels;
    const int nch = mVolume.channels;
    const Interpretation interp = cs.interpretation;
    VOXWALL_CHECK(interp != Interpretation::Grey);
    VOXWALL_CHECK(interp != Interpretation::Rgb || nch == 3);
    VOXWALL_CHECK(interp != Interpretation::Rgba || nch == 4);
    VOXWALL_CHECK(interp != Interpretation::Multichannel || int(cs.channels.size()) == nch);
    VOXWALL_CHECK(cs.window[1] > cs.window[0]);

    ColourFrame f;
    f.interp = interp;
    f.channels = nch;
    f.additive = cs.blend == ChannelBlend::Additive;
    f.cw = {float(1.0 / (cs.window[1] - cs.window[0])),
            float(-cs.window[0] / (cs.window[1] - cs.window[0]))};
    std::vector<TransferFunction> tfs;  // per pass
    auto pass = [&](const TransferFunction& tf, int channel) {
        Pass p;
        p.c = contextOf(
            planSampling(mVolume, tf, level, objectToClip, params, target.width, target.height),
            level);
        p.lut = p.c.s.lutStep > 0 ? correctedLut(tf, p.c.s.lutStep, params.opacityUnit) : tf.lut();
        p.channel = channel;
        p.colours = 0;
        for (const auto& e : p.lut)
            for (int ch = 0; ch < 3; ++ch) p.colours |= e[size_t(ch)] > 0 ? 1u << ch : 0u;
        p.rgb = packRgb(p.lut.data());
        p.alphaPairs.resize(kLut);
        packAlphaPairs(&p.lut[0][3], 4, p.alphaPairs.data());
        f.passes.push_back(std::move(p));
        tfs.push_back(tf);
    };
    if (interp == Interpretation::Multichannel) {
        for (int ch = 0; ch < nch; ++ch)
            if (cs.channels[size_t(ch)].visible) pass(cs.channels[size_t(ch)].tf, ch);
        // One read a sample for alpha and colour where the passes' colour errors fit the budget:
        // each pass the closer of its hue and shades and its half entries' colours; where their
        // sum does not fit, the hues that fit a pass's share of it, the others both tables.
        const size_t n = f.passes.size();
        std::vector<float> es(n), er(n);
        float err = 0;
        for (size_t i = 0; i < n; ++i) {
            Pass& p = f.passes[i];
            es[i] = packAlphaShade(p.lut.data(), p.hue, p.alphaShade);
            er[i] = packAlphaRgb(p.lut.data(), p.alphaPairs.data(), p.alphaRgb);
            err = f.additive ? err + std::min(es[i], er[i]) : std::max(err, std::min(es[i], er[i]));
        }
        const bool fits = err <= kAlphaRgbBudget;
        for (size_t i = 0; i < n; ++i) {
            const bool shade = fits ? es[i] <= er[i] : es[i] <= kAlphaRgbBudget / float(n);
            if (!shade) f.passes[i].alphaShade = {};
            if (shade || !fits) f.passes[i].alphaRgb = {};
        }
        glm::vec3 top(0.0f);  // the passes' largest colours, summed
        for (const Pass& p : f.passes) {
            glm::vec3 m(0.0f);
            for (const auto& e : p.lut) m = glm::max(m, glm::vec3(e[0], e[1], e[2]));
            top += m;
        }
        f.canFill =
            f.additive && f.passes.size() > 1 && glm::all(glm::greaterThan(top, glm::vec3(1.0f)));
    } else {
        pass(mTf, 0);
    }
    mLastSamples = 0;
    if (f.passes.empty()) return;  // every channel hidden: nothing to draw
    if (interp == Interpretation::Rgba && f.passes[0].c.s.lutStep > 0) {
        const float lenUnits = float(f.passes[0].c.s.lutStep / params.opacityUnit);
        std::vector<float> a(kLut);
        for (int i = 0; i < kLut; ++i) a[size_t(i)] = correctAlpha(float(i) / (kLut - 1), lenUnits);
        f.alphaOfA.resize(kLut);
        packAlphaPairs(a.data(), 1, f.alphaOfA.data());
    } else if (interp == Interpretation::Rgba && params.mode == Mode::Composite) {
        std::vector<float> ramp(kLut);  // a over one unit at a
        for (int i = 0; i < kLut; ++i) ramp[size_t(i)] = float(i) / (kLut - 1);
        f.aSteps =
            stepTables(f.passes[0].c, ramp.data(), 1, *mPool, mAStepAlphas, mAStepPairs, mAStepKey);
        if (f.aSteps.count > 0) f.aStepPairs = mAStepPairs.data();
    }

    // Empty-space leaping over the level's own cells, classified by the channel settings.
    std::optional<CellMap> own;
    if (params.emptySpaceSkipping && params.mode != Mode::Mip && nch <= CellMap::kMaxChannels) {
        VOXWALL_CHECK(!cells || (cells->dims() == level.dims && cells->channels() == nch));
        if (!cells) cells = &own.emplace(level.dims, level.sampleType, samples, *mPool, nch);
        const ColourVisibility vis(f, cs, params.mode, level.sampleType, tfs);
        CellMap::Key key;
        key.mode = params.mode;
        key.classId = vis.classId();
        const uint8_t* dist = cells->distances(key, std::cref(vis));
        if (cells->worthLeaping()) {  // else little to leap: drawn without the map
            RayContext& c = f.passes[0].c;
            c.dist = dist;
            const Vec3i g = cells->grid();
            c.gridSize = glm::ivec3(int(g.x), int(g.y), int(g.z));
        }
    }
    const RayContext& geo = f.passes.front().c;  // the geometry is the same for every pass

    if (mSimd &&
        drawBlocksSimd(*mPool, params, level, samples, target, mLastSamples,
                       [&](const SimdBlock& b) { return drawColourBlockSimd(f, b, target); }))
        return;
    const int bw = (target.width + kBlock - 1) / kBlock, bh = (target.height + kBlock - 1) / kBlock;
    std::atomic<uint64_t> total{0};
    auto run = [&]<class T>(const T* data) {
        const size_t sx = size_t(nch);
        const Voxels<T> vol{data,
                            int(level.dims.x),
                            int(level.dims.y),
                            int(level.dims.z),
                            sx,
                            sx * size_t(level.dims.x),
                            sx * size_t(level.dims.x * level.dims.y)};
        auto draw = [&]<bool kLinear, Mode kMode>() {
            auto pixel = [&](const Ray& ray, uint64_t& n) -> glm::vec4 {
                switch (interp) {
                    case Interpretation::Rgb:
                        return castColour<T, kLinear, kMode, false>(f.passes[0], f.cw, vol, ray, n);
                    case Interpretation::Rgba:
                        return castColour<T, kLinear, kMode, true>(f.passes[0], f.cw, vol, ray, n);
                    default:
                        return castChannels<T, kLinear, kMode>(f.passes, nch, f.additive, vol, ray,
                                                               n);
                }
            };
            mPool->parallelFor(size_t(bw) * size_t(bh), [&](size_t i) {
                total += drawRays(geo, int(i % size_t(bw)) * kBlock, int(i / size_t(bw)) * kBlock,
                                  target, pixel);
            });
        };
        forModes(params, draw);
    };
    forSampleType(level.sampleType, samples.data(), run);
    mLastSamples = total;
}

}  // namespace voxwall::render
