// CpuRayCasterColour.cpp — the CPU ray caster for colour and multi-channel volumes (Channels.h):
// the GL shader's kRaycastColourFragment (Shaders.h) in C++, a scalar loop over C interleaved
// channels. Rgb / Rgba march once, sampling every colour channel at each plane; Multichannel
// marches once per visible channel, each classified by its own TF, and combines the pictures
// (Additive: sum clamped to 1; Max: largest per component). No empty-space skipping: the map
// holds one channel's value ranges.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "CpuRayCasterKernel.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/cpu/CpuRayCaster.h"

namespace voxwall::render {

namespace {

using namespace cpu;

constexpr float kLumR = 0.2126f, kLumG = 0.7152f, kLumB = 0.0722f;

/// The C interleaved channels of a level volume, read with GL's texture conventions (as Texels):
/// `n` channels from `first` at once, the trilinear weights computed once for all of them.
template <class T>
struct Voxels {
    const T* data;
    int nx, ny, nz;
    size_t sx, sy, sz;  ///< sample strides of x, y, z (sx = C)

    template <bool kLinear>
    void sample(glm::vec3 s, int first, int n, float* out) const {
        using Tx = Texels<T>;
        if constexpr (!kLinear) {
            const int x = int(Tx::clampTo(s.x + 0.5f, nx)), y = int(Tx::clampTo(s.y + 0.5f, ny));
            const int z = int(Tx::clampTo(s.z + 0.5f, nz));
            const T* p = data + size_t(x) * sx + size_t(y) * sy + size_t(z) * sz + size_t(first);
            for (int i = 0; i < n; ++i) out[i] = float(p[i]);
        } else {
            const float x = Tx::clampTo(s.x, nx), y = Tx::clampTo(s.y, ny),
                        z = Tx::clampTo(s.z, nz);
            const int x0 = int(x), y0 = int(y), z0 = int(z);
            const float fx = x - float(x0), fy = y - float(y0), fz = z - float(z0);
            const size_t dx = x0 + 1 < nx ? sx : 0, dy = y0 + 1 < ny ? sy : 0,
                         dz = z0 + 1 < nz ? sz : 0;
            const T* base =
                data + size_t(x0) * sx + size_t(y0) * sy + size_t(z0) * sz + size_t(first);
            for (int i = 0; i < n; ++i) {
                const T* p = base + i;
                const float c00 = float(p[0]) + fx * (float(p[dx]) - float(p[0]));
                const float c10 = float(p[dy]) + fx * (float(p[dy + dx]) - float(p[dy]));
                const float c01 = float(p[dz]) + fx * (float(p[dz + dx]) - float(p[dz]));
                const float c11 =
                    float(p[dz + dy]) + fx * (float(p[dz + dy + dx]) - float(p[dz + dy]));
                const float c0 = c00 + fy * (c10 - c00);
                const float c1 = c01 + fy * (c11 - c01);
                out[i] = c0 + fz * (c1 - c0);
            }
        }
    }
    template <bool kLinear>
    float one(glm::vec3 s, int c) const {
        float v;
        sample<kLinear>(s, c, 1, &v);
        return v;
    }
    template <bool kLinear>
    float luminance(glm::vec3 s) const {
        float v[3];
        sample<kLinear>(s, 0, 3, v);
        return kLumR * v[0] + kLumG * v[1] + kLumB * v[2];
    }
};

/// One march: the plan (window, iso and its colour from this pass's TF) and its table.
struct Pass {
    RayContext c;
    std::vector<std::array<float, 4>> lut;  ///< alpha corrected for c.s.lutStep where > 0
    int channel = 0;                        ///< Multichannel: the channel marched
};

/// Rgb / Rgba: stored value -> [0, 1] for every colour channel (and alpha).
struct ColourWindow {
    float scale, offset;
    float operator()(float raw) const { return std::clamp(raw * scale + offset, 0.0f, 1.0f); }
};

/// Blinn-Phong with a headlight (kernel's shade) in a given colour.
glm::vec3 shadeColour(const RayContext& c, glm::vec3 g, glm::vec3 d, glm::vec3 colour) {
    const glm::vec3 v = -glm::normalize(d * c.worldScale);
    if (glm::dot(g, g) < 1e-12f) return colour * 0.6f;
    const glm::vec3 n = -glm::normalize(g);
    const float diffuse = std::abs(glm::dot(n, v));
    const float specular = std::pow(diffuse, 40.0f);
    return colour * (0.2f + 0.8f * diffuse) + glm::vec3(0.25f * specular);
}

/// The gradient as the kernel's isoColor takes it, of f (raw units) at texel coordinate p.
template <class F>
glm::vec3 gradientAt(const RayContext& c, glm::vec3 p, glm::ivec3 dims, F f) {
    const glm::vec3 g(f(p + glm::vec3(1, 0, 0)) - f(p - glm::vec3(1, 0, 0)),
                      f(p + glm::vec3(0, 1, 0)) - f(p - glm::vec3(0, 1, 0)),
                      f(p + glm::vec3(0, 0, 1)) - f(p - glm::vec3(0, 0, 1)));
    return g * c.gradScale * 0.5f * glm::vec3(dims) * glm::vec3(c.s.texScale) / c.worldScale;
}

/// The planes a ray crosses: k from kBegin to kEnd, t(k).
struct March {
    float so, sd, j;
    int k, kEnd;
    March(const RayContext& c, const Ray& r)
        : so(glm::dot(c.planeNormal, r.o)), sd(glm::dot(c.planeNormal, r.d)), j(r.jitter) {
        k = int(std::ceil((so + r.tEnter * sd - c.c0) / c.dc - j));
        kEnd = int(std::floor((so + r.tExit * sd - c.c0) / c.dc - j));
    }
    float t(const RayContext& c, int kk) const { return (c.c0 + (float(kk) + j) * c.dc - so) / sd; }
};

/// Rgb / Rgba: one march over the colour channels; premultiplied RGBA.
template <class T, bool kLinear, Mode kMode, bool kRgba>
glm::vec4 castColour(const Pass& P, ColourWindow cw, const Voxels<T>& vol, const Ray& ray,
                     uint64_t& samples) {
    if (!ray.hits()) return glm::vec4(0.0f);
    const RayContext& c = P.c;
    constexpr int n = kRgba ? 4 : 3;
    const glm::ivec3 dims(vol.nx, vol.ny, vol.nz);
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
                if (a > 0) a = 1.0f - std::pow(std::max(1.0f - a, 0.0f), lenUnits);
            } else {
                a = lut(y * c.vScale + c.vOffset).a;
                if (a > 0 && !corrected) a = 1.0f - std::pow(std::max(1.0f - a, 0.0f), lenUnits);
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
                const float th = tPrev >= 0 && y > yPrev
                                     ? tPrev + (t - tPrev) * (c.isoRaw - yPrev) / (y - yPrev)
                                     : t;
                const glm::vec3 p = texO + th * texD;
                float h[4];
                vol.template sample<kLinear>(p, 0, 3, h);
                const glm::vec3 g = gradientAt(
                    c, p, dims, [&](glm::vec3 q) { return vol.template luminance<kLinear>(q); });
                acc = glm::vec4(shadeColour(c, g, ray.d, glm::vec3(cw(h[0]), cw(h[1]), cw(h[2]))),
                                1.0f);
                break;
            }
        }
        tPrev = t;
        yPrev = y;
    }
    samples += uint64_t(taken);
    if constexpr (kMode == Mode::Mip) {
        const glm::vec3 rgb(cw(best[0]), cw(best[1]), cw(best[2]));
        if constexpr (kRgba) {
            const float a = cw(best[3]);
            acc = glm::vec4(rgb * a, a);
        } else {
            acc = lut(yMax * c.vScale + c.vOffset).a > 0 ? glm::vec4(rgb, 1.0f) : glm::vec4(0.0f);
        }
    }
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
    const glm::ivec3 dims(vol.nx, vol.ny, vol.nz);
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
                    const float al =
                        corrected ? col.a : 1.0f - std::pow(std::max(1.0f - col.a, 0.0f), lenUnits);
                    acc[i] += (1.0f - acc[i].a) * glm::vec4(glm::vec3(col) * al, al);
                    if (acc[i].a >= c.opaque) done[i] = true, --live;
                }
            } else if constexpr (kMode == Mode::Mip) {
                vMax[i] = std::max(vMax[i], raw);
            } else {
                const float iso = P.c.isoRaw;
                if (raw >= iso) {
                    const float th = tPrev >= 0 && raw > vPrev[i]
                                         ? tPrev + (t - tPrev) * (iso - vPrev[i]) / (raw - vPrev[i])
                                         : t;
                    const int ch = P.channel;
                    const glm::vec3 g = gradientAt(P.c, texO + th * texD, dims, [&](glm::vec3 q) {
                        return vol.template one<kLinear>(q, ch);
                    });
                    acc[i] = glm::vec4(shadeColour(P.c, g, ray.d, P.c.isoColor), 1.0f);
                    done[i] = true, --live;
                }
            }
            vPrev[i] = raw;
        }
        tPrev = t;
    }
    samples += taken;
    glm::vec4 sum(0.0f);
    for (int i = 0; i < n; ++i) {
        glm::vec4 q = acc[i];
        if constexpr (kMode == Mode::Mip) {
            const Pass& P = passes[size_t(i)];
            const glm::vec4 col = Lut{P.lut.data()}(vMax[i] * P.c.vScale + P.c.vOffset);
            q = col.a > 0 ? glm::vec4(glm::vec3(col), 1.0f) : glm::vec4(0.0f);
        }
        sum = additive ? glm::min(sum + q, glm::vec4(1.0f)) : glm::max(sum, q);
    }
    return sum;
}

}  // namespace

void CpuRayCaster::renderColour(const LevelPlacement& level, std::span<const std::byte> samples,
                                const glm::dmat4& objectToClip, const RenderParams& params,
                                FloatImage& target) {
    const ChannelSettings& cs = mChannels;
    const int nch = mVolume.channels;
    const Interpretation interp = cs.interpretation;
    VOXWALL_CHECK(interp != Interpretation::Grey);
    VOXWALL_CHECK(interp != Interpretation::Rgb || nch == 3);
    VOXWALL_CHECK(interp != Interpretation::Rgba || nch == 4);
    VOXWALL_CHECK(interp != Interpretation::Multichannel || int(cs.channels.size()) == nch);
    VOXWALL_CHECK(cs.window[1] > cs.window[0]);

    auto pass = [&](const TransferFunction& tf, int channel) {
        Pass p;
        p.c = contextOf(
            planSampling(mVolume, tf, level, objectToClip, params, target.width, target.height),
            level);
        p.lut = p.c.s.lutStep > 0 ? correctedLut(tf, p.c.s.lutStep, params.opacityUnit) : tf.lut();
        p.channel = channel;
        return p;
    };
    std::vector<Pass> passes;
    if (interp == Interpretation::Multichannel) {
        for (int ch = 0; ch < nch; ++ch)
            if (cs.channels[size_t(ch)].visible)
                passes.push_back(pass(cs.channels[size_t(ch)].tf, ch));
    } else {
        passes.push_back(pass(mTf, 0));
    }
    mLastSamples = 0;
    if (passes.empty()) return;                // every channel hidden: nothing to draw
    const RayContext& geo = passes.front().c;  // the geometry is the same for every pass
    const ColourWindow cw{float(1.0 / (cs.window[1] - cs.window[0])),
                          float(-cs.window[0] / (cs.window[1] - cs.window[0]))};
    const bool additive = cs.blend == ChannelBlend::Additive;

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
                        return castColour<T, kLinear, kMode, false>(passes[0], cw, vol, ray, n);
                    case Interpretation::Rgba:
                        return castColour<T, kLinear, kMode, true>(passes[0], cw, vol, ray, n);
                    default:
                        return castChannels<T, kLinear, kMode>(passes, nch, additive, vol, ray, n);
                }
            };
            mPool->parallelFor(size_t(bw) * size_t(bh), [&](size_t i) {
                const int bx = int(i % size_t(bw)) * kBlock, by = int(i / size_t(bw)) * kBlock;
                const int x1 = std::min(bx + kBlock, target.width),
                          y1 = std::min(by + kBlock, target.height);
                uint64_t n = 0;
                for (int py = by; py < y1; ++py) {
                    const int row = target.height - 1 - py;  // images go top-down
                    for (int px = bx; px < x1; ++px) {
                        Ray ray = makeRay(geo, float(px) + 0.5f, float(py) + 0.5f);
                        if (geo.s.jitter)
                            ray.jitter =
                                rayJitter(px + geo.s.jitterOrigin.x, py + geo.s.jitterOrigin.y);
                        const glm::vec4 src = pixel(ray, n);
                        float* dst =
                            &target.rgba[(size_t(row) * size_t(target.width) + size_t(px)) * 4];
                        const float keep = 1.0f - src.a;
                        for (int k = 0; k < 4; ++k) dst[k] = src[k] + keep * dst[k];
                    }
                }
                total += n;
            });
        };
        forModes(params, draw);
    };
    forSampleType(level.sampleType, samples.data(), run);
    mLastSamples = total;
}

}  // namespace voxwall::render
