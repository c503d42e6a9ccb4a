// voxwall/render/CellVisibility.h — whether a cell of an empty-space map may hold a visible
// sample, from its value ranges: the one rule by which both backends leap empty space (GL from
// the store's EmptySpaceMap into its occupancy texture, the CPU ray caster into its CellMap).
//
// A cell is empty only when no sample that falls in it can be visible, so a picture drawn with
// leaping equals the one drawn without. The rules are conservative by a little: a sample's value
// and its LUT coordinate are float arithmetic on either backend (GL interpolates the table
// linearly, clamped at both ends), so a value at a cell's bound may round to just beyond it.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxwall/core/SampleType.h"
#include "voxwall/render/Channels.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

/// Whether a range of LUT coordinates [u(lo), u(hi)] (u = v * scale + offset) reaches a visible
/// entry (alpha > 0) of a TF. A sample at table position x = u * (kLutSize - 1) reads entries
/// floor(x) and floor(x) + 1, entry 0 alone where u is clamped to 0 and the last where clamped to
/// 1, so the entries from floor(x(lo)) to ceil(x(hi)) count. u is widened on each side by 1e-5
/// of |v * scale| + |offset|, a hundred times its float rounding on either backend: a fixed
/// margin would be too small where the window is narrow against the values (16-bit data) and
/// would reach entry 1 from an exact 0. O(1) a range (visible entries are counted).
class LutReach {
  public:
    explicit LutReach(const TransferFunction& tf);
    bool operator()(float lo, float hi, float scale, float offset) const;
    /// FNV-1a on from h over what its answers depend on (which entries are visible).
    uint64_t hashOn(uint64_t h) const;

  private:
    std::array<int, TransferFunction::kLutSize + 1> mPrefix{};
};

/// Which cells of a grey volume may hold a visible sample, from the cell's range [lo, hi] of raw
/// (stored) values, as both backends' grey loops classify samples: composite where the range
/// reaches a visible TF entry (LutReach, u = v * scale + offset); iso where hi reaches the iso
/// value (widened as ColourCells widens it: the crossing is refined between samples, and a ray
/// that starts inside a cell wholly above the iso value hits at once); Mip every cell.
class GreyCells {
  public:
    GreyCells(const TransferFunction& tf, Mode mode, float scale, float offset, float isoRaw);
    bool operator()(const uint32_t* lo, const uint32_t* hi) const;

  private:
    LutReach mReach;
    Mode mMode;
    float mScale, mOffset, mIsoRaw;
};

/// Which cells of a colour or multi-channel volume (Channels.h) may hold a visible sample, from
/// the cell's range [lo[c], hi[c]] of raw (stored) values of each channel c, as both backends'
/// colour loops classify samples:
/// - Rgba composite: by A through the colour window (transparent where A is at or below the
///   window's low end);
/// - Rgb composite: by the luminance through the TF; Y is linear in R, G, B with positive
///   weights, so its range over the cell lies within [Y(lo), Y(hi)];
/// - Rgb / Rgba iso: where the luminance can reach the iso value;
/// - Multichannel: where a drawn channel's range reaches a visible entry of its TF (composite)
///   or its iso value; hidden channels are not drawn, so they never make a cell visible;
/// - Mip: every cell (the largest value decides: nothing is skippable by range).
/// The value bounds are widened by a millionth of themselves (a trilinear sample of values up to
/// hi is exactly hi at most, up to float rounding), an iso bound by 1e-3 more (the crossing is
/// refined between samples); LUT coordinates as LutReach widens them.
class ColourCells {
  public:
    /// One quantity drawn: the luminance (Rgb, Rgba) or a visible channel (Multichannel).
    struct Drawn {
        int channel = 0;  ///< Multichannel: whose range; unused for the luminance
        const TransferFunction* tf = nullptr;  ///< its table (read by the constructor only)
        float scale = 1, offset = 0;           ///< LUT coordinate u = v * scale + offset
        float isoRaw = 0;                      ///< iso: raw values at or above it are hits
    };
    /// The quantity as the sampling plan `s` (planSampling with `tf`) of a level of sample type
    /// `type` classifies it, in raw values: as the backends' loops compute it.
    static Drawn drawnOf(const Sampling& s, SampleType type, const TransferFunction& tf,
                         int channel = 0);

    /// cs: the interpretation (not Grey) and the colour window; drawn: one entry for Rgb / Rgba
    /// (the luminance through the backend's TF), the visible channels for Multichannel.
    ColourCells(const ChannelSettings& cs, Mode mode, const std::vector<Drawn>& drawn);

    /// Whether a cell whose channel c ranges over [lo[c], hi[c]] may hold a visible sample.
    bool operator()(const uint32_t* lo, const uint32_t* hi) const;
    /// A name for this classification, never 0: a hash of everything its answers depend on (the
    /// interpretation, mode, window, each drawn quantity's channel, LUT coordinates, iso value
    /// and LutReach), so that a map made by it can be kept for it.
    uint64_t id() const;

  private:
    Interpretation mInterp;
    Mode mMode;
    float mAScale, mAOffset;  ///< Rgba: A's colour-window coordinate a = v * scale + offset
    std::vector<Drawn> mDrawn;
    std::vector<LutReach> mReach;  ///< per drawn entry
};

}  // namespace voxwall::render
