// Tests for voxwall/core/Checked.h and the checked Vec3i::product.
#include "voxwall/core/Checked.h"

#include <gtest/gtest.h>

using namespace voxwall;

TEST(Checked, MulAndAddReportOverflow) {
    EXPECT_EQ(mulChecked(int64_t{1} << 31, int64_t{1} << 31), int64_t{1} << 62);
    EXPECT_FALSE(mulChecked(int64_t{1} << 32, int64_t{1} << 32));
    EXPECT_FALSE(addChecked(INT64_MAX, int64_t{1}));
    EXPECT_FALSE(addChecked(UINT64_MAX - 3, uint64_t{4}));
    EXPECT_EQ(addChecked(UINT64_MAX - 3, uint64_t{3}), UINT64_MAX);
}

TEST(Checked, ProductOfDimsThatWrapIsRefused) {
    // 4194304 * 4194304 * 1048576 = 2^64: wraps to 0 in plain int64 arithmetic.
    const Vec3i wraps{4194304, 4194304, 1048576};
    EXPECT_FALSE(productChecked(wraps));
    EXPECT_THROW((void)wraps.product(), InternalError);
    const Box3i whole{{0, 0, 0}, wraps};
    EXPECT_THROW((void)whole.volume(), InternalError);
    EXPECT_EQ((Vec3i{3, 5, 7}.product()), 105);
}

TEST(Checked, CheckDimsBoundsEachAxisAndTheCount) {
    EXPECT_EQ(checkDims("f.nii", {181, 217, 181}), 181 * 217 * 181);
    EXPECT_EQ(checkDims("f", {kMaxDim, 1, 1}), kMaxDim);
    EXPECT_THROW(checkDims("f", {kMaxDim + 1, 1, 1}), FormatError);
    EXPECT_THROW(checkDims("f", {0, 5, 5}), FormatError);
    EXPECT_THROW(checkDims("f", {-1, 5, 5}), FormatError);
    EXPECT_THROW(checkDims("f", {int64_t{1} << 30, int64_t{1} << 30, 1 << 10}), FormatError);
    try {
        checkDims("victim.nrrd", {int64_t{1} << 32, 1, 1});
        FAIL();
    } catch (const FormatError& e) {
        EXPECT_NE(std::string(e.what()).find("victim.nrrd: "), std::string::npos) << e.what();
    }
}

TEST(Checked, CheckedBytesRefusesWrap) {
    EXPECT_EQ(checkedBytes("f", int64_t{1} << 48, 2), int64_t{1} << 49);
    EXPECT_THROW(checkedBytes("f", int64_t{1} << 62, 8), FormatError);
    EXPECT_THROW(checkedBytes("f", -1, 8), FormatError);
}
