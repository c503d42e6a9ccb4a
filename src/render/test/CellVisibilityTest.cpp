// CellVisibilityTest.cpp — the LUT reach of a value range and the colour cells' classification
// (CellVisibility.h) on analytic cases: LUT coordinates chosen so that raw value v sits on table
// entry v, so which entries a range reaches is known exactly.
#include "voxwall/render/CellVisibility.h"

#include <gtest/gtest.h>

#include <array>
#include <tuple>
#include <vector>

#include "voxwall/render/EmptySpaceMap.h"

namespace voxwall::render::test {
namespace {

constexpr int kN = TransferFunction::kLutSize;
constexpr float kScale = 1.0f / float(kN - 1);  // raw value v -> table entry v
constexpr int kEdge = 500;

/// Opaque from entry kEdge up (rising) or up to entry kEdge (falling), transparent elsewhere.
TransferFunction step(bool rising) {
    const double e = double(kEdge) / (kN - 1), h = 0.5 / (kN - 1);
    const float lo = rising ? 0 : 1, hi = rising ? 1 : 0;
    TransferFunction tf("step", {{0.0, 1, 1, 1, lo},
                                 {e + (rising ? -h : h), 1, 1, 1, lo},
                                 {e + (rising ? h / 2 : 1.5 * h), 1, 1, 1, hi},
                                 {1.0, 1, 1, 1, hi}});
    return tf;
}

/// The first and last visible entries of a table.
std::array<int, 2> visibleEntries(const TransferFunction& tf) {
    int first = -1, last = -1;
    for (int i = 0; i < kN; ++i)
        if (tf.lut()[size_t(i)][3] > 0) {
            if (first < 0) first = i;
            last = i;
        }
    return {first, last};
}

TEST(CellVisibility, TheStepTablesChangeAtTheEdgeEntry) {
    EXPECT_EQ(visibleEntries(step(true)), (std::array<int, 2>{kEdge, kN - 1}));
    EXPECT_EQ(visibleEntries(step(false)), (std::array<int, 2>{0, kEdge}));
}

// A sample at table position x reads entries floor(x) and floor(x) + 1: a range reaches the
// entries from floor(x(lo)) to ceil(x(hi)), one beyond each integer bound, clamped at the ends.
TEST(CellVisibility, LutReachCountsTheNeighbouringEntriesAndClamps) {
    const LutReach up(step(true)), down(step(false));
    EXPECT_FALSE(up(0, kEdge - 2, kScale, 0));
    EXPECT_TRUE(up(kEdge - 1, kEdge - 1, kScale, 0));  // entry kEdge is read beside kEdge - 1
    EXPECT_TRUE(up(kEdge - 0.5f, kEdge - 0.5f, kScale, 0));
    EXPECT_FALSE(up(kEdge - 1.5f, kEdge - 1.5f, kScale, 0));  // entries 498 and 499
    // The margin for rounding, 1e-5 of u (0.005 entries at 499): 498.998 may be a sample just
    // above 499, 498.98 not.
    EXPECT_TRUE(up(kEdge - 1.002f, kEdge - 1.002f, kScale, 0));
    EXPECT_FALSE(up(kEdge - 1.02f, kEdge - 1.02f, kScale, 0));
    // A window narrow against the values: the margin grows with them (0.8 entries here).
    const float far = -40000 * kScale;
    EXPECT_TRUE(up(40000 + kEdge - 1.3f, 40000 + kEdge - 1.3f, kScale, far));
    EXPECT_FALSE(up(40000 + kEdge - 2, 40000 + kEdge - 2, kScale, far));
    // An exact 0 under a window from 0 reads entry 0 alone.
    EXPECT_FALSE(LutReach(channelRamp({1, 1, 1}))(0, 0, kScale, 0));
    EXPECT_TRUE(LutReach(channelRamp({1, 1, 1}))(0, 1, kScale, 0));
    EXPECT_TRUE(up(5000, 6000, kScale, 0));              // above the table: its last entry
    EXPECT_TRUE(down(kEdge + 1, kEdge + 1, kScale, 0));  // entry kEdge is read below kEdge + 1
    EXPECT_FALSE(down(kEdge + 2, 60000, kScale, 0));
    // Below the table (u < 0): its first entry, visible in the falling table only.
    const float offset = -100 * kScale;
    EXPECT_TRUE(down(0, 50, kScale, offset));
    EXPECT_FALSE(up(0, 50, kScale, offset));
    EXPECT_FALSE(up(kEdge + 100 - 2, kEdge + 100 - 2, kScale, offset));
    EXPECT_TRUE(up(kEdge + 100 - 1, kEdge + 100 - 1, kScale, offset));
}

// Grey: the range through the TF (LutReach), iso by the upper bound alone (a cell wholly above
// the iso value holds a hit for a ray that starts inside it), Mip every cell; the store's map
// (GL) and the CPU's map classify by this one rule.
TEST(CellVisibility, GreyCellsByTheTfAndTheStoresMapAgrees) {
    const TransferFunction up = step(true);
    const auto cell = [](const GreyCells& g, uint32_t lo, uint32_t hi) { return g(&lo, &hi); };
    const GreyCells composite(up, Mode::Composite, kScale, 0, 0);
    EXPECT_FALSE(cell(composite, 0, kEdge - 2));
    EXPECT_TRUE(cell(composite, kEdge - 1, kEdge - 1));
    const GreyCells iso(up, Mode::Iso, kScale, 0, 100);
    EXPECT_TRUE(cell(iso, 0, 100));
    EXPECT_TRUE(cell(iso, 200, 300));  // wholly above: visible
    EXPECT_FALSE(cell(iso, 0, 99));
    EXPECT_TRUE(cell(GreyCells(up, Mode::Mip, kScale, 0, 0), 0, 0));

    // A row of 5 cells, one voxel each, with the middle cell's range [lo, hi]: the map marks the
    // middle cell and its neighbours visible exactly when GreyCells says the cell is (the other
    // cells are 0: transparent under the rising table, below the iso value).
    // Window [0, kN - 1] in stored values is the same u = v * kScale.
    for (const auto& [mode, lo, hi] :
         std::vector<std::tuple<Mode, uint32_t, uint32_t>>{{Mode::Composite, 0, kEdge - 2},
                                                           {Mode::Composite, kEdge - 1, kEdge - 1},
                                                           {Mode::Iso, 200, 300},
                                                           {Mode::Iso, 0, 99}}) {
        EmptySpaceMap map({5, 1, 1}, {1, 1, 1});
        map.setRange({2, 0, 0}, lo, hi);
        const auto v = map.visibility(up, 0, kN - 1, mode, 100);
        const bool expect = cell(GreyCells(up, mode, kScale, 0, 100), lo, hi);
        EXPECT_EQ(v, (std::vector<uint8_t>{0, expect, expect, expect, 0}))
            << int(mode) << " " << lo << " " << hi;
    }
}

ChannelSettings settings(Interpretation interp, std::array<double, 2> window = {0, 255}) {
    ChannelSettings cs;
    cs.interpretation = interp;
    cs.window = window;
    return cs;
}

bool visible(const ColourCells& cells, std::vector<uint32_t> lo, std::vector<uint32_t> hi) {
    return cells(lo.data(), hi.data());
}

// Rgb composite: the luminance's bounds through the TF, Y = 0.2126 R + 0.7152 G + 0.0722 B.
TEST(CellVisibility, RgbByTheLuminanceThroughTheTf) {
    const TransferFunction up = step(true), down = step(false);
    const ColourCells rising(settings(Interpretation::Rgb), Mode::Composite,
                             {{0, &up, kScale, 0, 0}});
    const auto grey = [](uint32_t v) { return std::vector<uint32_t>{v, v, v}; };
    EXPECT_FALSE(visible(rising, grey(0), grey(kEdge - 2)));
    EXPECT_TRUE(visible(rising, grey(kEdge - 1), grey(kEdge - 1)));
    EXPECT_TRUE(visible(rising, grey(0), grey(kN - 1)));
    // Red up to 1023 is a luminance of 217.5 at most: transparent; green up to 700 reaches 500.6.
    EXPECT_FALSE(visible(rising, {0, 0, 0}, {1023, 0, 0}));
    EXPECT_TRUE(visible(rising, {0, 0, 0}, {0, 700, 0}));
    EXPECT_FALSE(visible(rising, {0, 0, 0}, {0, 696, 0}));  // 497.8: entries up to 498

    const ColourCells falling(settings(Interpretation::Rgb), Mode::Composite,
                              {{0, &down, kScale, 0, 0}});
    EXPECT_TRUE(visible(falling, grey(kEdge + 1), grey(kEdge + 1)));
    EXPECT_FALSE(visible(falling, grey(kEdge + 2), grey(kN - 1)));
    EXPECT_TRUE(visible(falling, grey(0), grey(0)));
}

// Rgba composite: A through the colour window alone (transparent at or below its low end; the
// bound itself counts, widened for rounding); the colours do not matter.
TEST(CellVisibility, RgbaByAThroughTheColourWindow) {
    const TransferFunction up = step(true);
    const ColourCells cells(settings(Interpretation::Rgba, {10, 255}), Mode::Composite,
                            {{0, &up, kScale, 0, 0}});
    EXPECT_FALSE(visible(cells, {0, 0, 0, 0}, {255, 255, 255, 9}));
    EXPECT_TRUE(visible(cells, {0, 0, 0, 0}, {255, 255, 255, 10}));
    EXPECT_TRUE(visible(cells, {0, 0, 0, 11}, {0, 0, 0, 11}));
    EXPECT_TRUE(visible(cells, {0, 0, 0, 0}, {0, 0, 0, 255}));
}

// Iso: where the luminance (Rgb, Rgba) can reach the iso value, a thousandth more for the
// refined crossing; Mip: every cell.
TEST(CellVisibility, IsoByTheLuminanceAndMipEverywhere) {
    const TransferFunction up = step(true);
    for (Interpretation interp : {Interpretation::Rgb, Interpretation::Rgba}) {
        const ColourCells iso(settings(interp), Mode::Iso, {{0, &up, kScale, 0, 100}});
        EXPECT_TRUE(visible(iso, {0, 0, 0, 0}, {100, 100, 100, 0}));
        EXPECT_FALSE(visible(iso, {0, 0, 0, 0}, {99, 99, 99, 255}));
        EXPECT_TRUE(visible(iso, {0, 0, 0, 0}, {0, 140, 0, 0}));   // Y = 100.1
        EXPECT_FALSE(visible(iso, {0, 0, 0, 0}, {0, 139, 0, 0}));  // Y = 99.4
        const ColourCells mip(settings(interp), Mode::Mip, {{0, &up, kScale, 0, 100}});
        EXPECT_TRUE(visible(mip, {0, 0, 0, 0}, {0, 0, 0, 0}));
    }
}

// Multichannel: any drawn channel's range through its own table (composite) or to its own iso
// value; a channel not drawn (hidden) never makes a cell visible, however bright.
TEST(CellVisibility, MultichannelByTheDrawnChannelsOnly) {
    const TransferFunction up = step(true), down = step(false);
    // Channel 0 hidden; channel 1 falling, channel 2 rising, each over its own offset.
    const std::vector<ColourCells::Drawn> drawn{{1, &down, kScale, -1000 * kScale, 1200},
                                                {2, &up, kScale, 0, 600}};
    const ColourCells cells(settings(Interpretation::Multichannel), Mode::Composite, drawn);
    EXPECT_FALSE(visible(cells, {1023, 2000, 0}, {1023, 2000, kEdge - 2}));
    EXPECT_TRUE(visible(cells, {0, 2000, 0}, {0, 2000, kEdge - 1}));
    EXPECT_TRUE(visible(cells, {0, 1000 + kEdge + 1, 0}, {0, 1000 + kEdge + 1, 0}));
    EXPECT_FALSE(visible(cells, {0, 1000 + kEdge + 2, 0}, {0, 1000 + kEdge + 2, 0}));

    const ColourCells iso(settings(Interpretation::Multichannel), Mode::Iso, drawn);
    EXPECT_FALSE(visible(iso, {0, 0, 0}, {60000, 1199, 599}));
    EXPECT_TRUE(visible(iso, {0, 0, 0}, {0, 1200, 0}));
    EXPECT_TRUE(visible(iso, {0, 0, 0}, {0, 0, 600}));
}

// The classification's name changes exactly where its answers can: a TF with other colours but
// the same visible entries keeps it (the cell map is kept), one more visible entry, another
// channel, offset, mode or interpretation changes it.
TEST(CellVisibility, TheIdFollowsWhatDecidesVisibility) {
    const TransferFunction up = step(true);
    // up's entries as points: in another colour, and opaque from 3 entries lower
    const auto asPoints = [&](std::array<float, 3> rgb, int from) {
        std::vector<TransferFunction::Point> pts;
        for (int i = 0; i < kN; ++i)
            pts.push_back({double(i) / (kN - 1), rgb[0], rgb[1], rgb[2],
                           i >= from ? 1.0f : up.lut()[size_t(i)][3]});
        return TransferFunction("points", pts);
    };
    const TransferFunction tinted = asPoints({1, 0.2f, 0}, kN),
                           wider = asPoints({1, 1, 1}, kEdge - 3);
    ASSERT_EQ(visibleEntries(tinted), visibleEntries(up));
    ASSERT_EQ(visibleEntries(wider)[0], kEdge - 3);
    const auto id = [](const TransferFunction& tf, int channel, float offset, Mode mode,
                       Interpretation interp = Interpretation::Multichannel) {
        const std::vector<ColourCells::Drawn> d{{channel, &tf, kScale, offset, 100}};
        return ColourCells(settings(interp), mode, d).id();
    };
    const uint64_t base = id(up, 1, 0, Mode::Composite);
    EXPECT_NE(base, 0u);
    EXPECT_EQ(id(tinted, 1, 0, Mode::Composite), base);
    EXPECT_NE(id(wider, 1, 0, Mode::Composite), base);
    EXPECT_NE(id(up, 2, 0, Mode::Composite), base);
    EXPECT_NE(id(up, 1, kScale, Mode::Composite), base);
    EXPECT_NE(id(up, 1, 0, Mode::Iso), base);
    EXPECT_NE(id(up, 0, 0, Mode::Composite, Interpretation::Rgb), base);
}

// drawnOf takes the numbers the backends' loops classify samples with from the sampling plan.
TEST(CellVisibility, DrawnOfTakesTheSamplingPlansNumbers) {
    Sampling s;
    s.window = {65535.0 / 1023, -0.25};
    s.iso = 0.5;
    const TransferFunction tf = step(true);
    const auto d = ColourCells::drawnOf(s, SampleType::UInt16, tf, 3);
    EXPECT_EQ(d.channel, 3);
    EXPECT_EQ(d.tf, &tf);
    EXPECT_FLOAT_EQ(d.scale, kScale);
    EXPECT_FLOAT_EQ(d.offset, -0.25f);
    EXPECT_FLOAT_EQ(d.isoRaw, 65535 * 0.5f);
}

}  // namespace
}  // namespace voxwall::render::test
