// OptionNamesTest.cpp — a library's message names a field; the front end's names replace it.
#include <gtest/gtest.h>

#include "voxwall/core/OptionNames.h"

namespace voxwall {
namespace {

TEST(OptionNames, InstalledFieldsAreReplacedAndOthersKept) {
    setOptionNames({{"volume", "--volume"}, {"scaleLevel", "--scale-level"}});
    EXPECT_EQ(withOptionNames("a.nii: `volume` 5 out of range"), "a.nii: --volume 5 out of range");
    EXPECT_EQ(withOptionNames("`scaleLevel` 2, not `volume`"), "--scale-level 2, not --volume");
    // Not an installed field: kept as written, and a backquote of it does not hide the next one.
    EXPECT_EQ(withOptionNames("`what` and `volume`"), "`what` and --volume");
    EXPECT_EQ(withOptionNames("a ` alone"), "a ` alone");
    EXPECT_EQ(withOptionNames("`volume"), "`volume");
    EXPECT_EQ(withOptionNames(""), "");
    setOptionNames({});
    EXPECT_EQ(withOptionNames("`volume` 5"), "`volume` 5");
}

}  // namespace
}  // namespace voxwall
