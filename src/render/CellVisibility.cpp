// CellVisibility.cpp — the LUT reach of a value range and the colour cells' classification.
#include "voxwall/render/CellVisibility.h"

#include <algorithm>
#include <cmath>

#include "voxwall/core/Error.h"

namespace voxwall::render {

namespace {

/// Below (above) any float sample of values down to lo (up to hi): exactly lo (hi) where all
/// are.
float lower(float lo) {
    return lo * (1 - 1e-6f);
}
float upper(float hi) {
    return hi * (1 + 1e-6f);
}
float luminance(const uint32_t* v) {
    return kLumR * float(v[0]) + kLumG * float(v[1]) + kLumB * float(v[2]);
}

/// FNV-1a over the bytes of `v`, on from h.
template <class V>
uint64_t fnvOn(uint64_t h, const V& v) {
    const auto* p = reinterpret_cast<const unsigned char*>(&v);
    for (size_t i = 0; i < sizeof(V); ++i) h = (h ^ p[i]) * 0x100000001b3ull;
    return h;
}

}  // namespace

LutReach::LutReach(const TransferFunction& tf) {
    for (size_t i = 0; i < size_t(TransferFunction::kLutSize); ++i)
        mPrefix[i + 1] = mPrefix[i] + (tf.lut()[i][3] > 0);
}

bool LutReach::operator()(float lo, float hi, float scale, float offset) const {
    constexpr int kN = TransferFunction::kLutSize;
    // The margin: u = v * scale + offset rounds by a few float epsilons of its terms' sizes on
    // either backend (GL normalizes v first, the CPU scales raw v); 1e-5 of them is a hundred
    // times that, and nothing where u is exactly 0 (a zero sample under a window from 0).
    const auto margin = [&](float v) { return 1e-5f * (std::abs(v * scale) + std::abs(offset)); };
    float u0 = lo * scale + offset, u1 = hi * scale + offset, m0 = margin(lo), m1 = margin(hi);
    if (u1 < u0) std::swap(u0, u1), std::swap(m0, m1);
    u0 = (u0 - m0) * float(kN - 1);
    u1 = (u1 + m1) * float(kN - 1);
    const int i0 = u0 >= float(kN - 1) ? kN - 1 : int(std::floor(std::max(u0, 0.0f)));
    const int i1 = u1 <= 0 ? 0 : int(std::ceil(std::min(u1, float(kN - 1))));
    return mPrefix[size_t(i1) + 1] - mPrefix[size_t(i0)] > 0;
}

GreyCells::GreyCells(const TransferFunction& tf, Mode mode, float scale, float offset, float isoRaw)
    : mReach(tf), mMode(mode), mScale(scale), mOffset(offset), mIsoRaw(isoRaw) {}

bool GreyCells::operator()(const uint32_t* lo, const uint32_t* hi) const {
    if (mMode == Mode::Mip) return true;
    if (mMode == Mode::Iso) return upper(float(hi[0])) + 1e-3f >= mIsoRaw;
    return mReach(float(lo[0]), float(hi[0]), mScale, mOffset);
}

uint64_t LutReach::hashOn(uint64_t h) const {
    for (const int n : mPrefix) h = fnvOn(h, n);
    return h;
}

ColourCells::Drawn ColourCells::drawnOf(const Sampling& s, SampleType type,
                                        const TransferFunction& tf, int channel) {
    const double vmax = sampleMax(type);
    return {channel, &tf, float(s.window.x / vmax), float(s.window.y), float(s.iso * vmax)};
}

ColourCells::ColourCells(const ChannelSettings& cs, Mode mode, const std::vector<Drawn>& drawn)
    : mInterp(cs.interpretation), mMode(mode), mDrawn(drawn) {
    VOXWALL_CHECK(mInterp != Interpretation::Grey);
    VOXWALL_CHECK(mInterp == Interpretation::Multichannel || drawn.size() == 1);
    VOXWALL_CHECK(cs.window[1] > cs.window[0]);
    mAScale = float(1.0 / (cs.window[1] - cs.window[0]));
    mAOffset = float(-cs.window[0] / (cs.window[1] - cs.window[0]));
    for (const Drawn& d : drawn) {
        VOXWALL_CHECK(d.tf);
        mReach.emplace_back(*d.tf);
    }
}

bool ColourCells::operator()(const uint32_t* lo, const uint32_t* hi) const {
    if (mMode == Mode::Mip) return true;
    const bool iso = mMode == Mode::Iso;
    if (mInterp != Interpretation::Multichannel) {
        if (mInterp == Interpretation::Rgba && !iso)
            return upper(float(hi[3])) * mAScale + mAOffset > 0;
        const Drawn& y = mDrawn[0];
        if (iso) return upper(luminance(hi)) + 1e-3f >= y.isoRaw;
        return mReach[0](lower(luminance(lo)), upper(luminance(hi)), y.scale, y.offset);
    }
    for (size_t i = 0; i < mDrawn.size(); ++i) {
        const Drawn& d = mDrawn[i];
        const size_t c = size_t(d.channel);
        if (iso ? upper(float(hi[c])) + 1e-3f >= d.isoRaw
                : mReach[i](lower(float(lo[c])), upper(float(hi[c])), d.scale, d.offset))
            return true;
    }
    return false;
}

uint64_t ColourCells::id() const {
    uint64_t h =
        fnvOn(fnvOn(fnvOn(fnvOn(0xcbf29ce484222325ull, mInterp), mMode), mAScale), mAOffset);
    for (size_t i = 0; i < mDrawn.size(); ++i) {
        const Drawn& d = mDrawn[i];
        h = mReach[i].hashOn(fnvOn(fnvOn(fnvOn(fnvOn(h, d.channel), d.scale), d.offset), d.isoRaw));
    }
    return h | 1;
}

}  // namespace voxwall::render
