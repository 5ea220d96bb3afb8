// FusionOptions checks for the tracking raycast's pyramid level (fusion.raycast_level).
#include <gtest/gtest.h>

#include <string>

#include "aquatof/recon/fusion.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;

// Oracle: the conventions (section 1): the error names the key and the offending value; every
// level the pyramid has is accepted.
TEST(FusionOptions, RaycastLevelMustBeALevelOfThePyramid) {
  FusionOptions o;
  for (int level = 0; level < o.pyramid.levels; ++level) {
    o.raycast_level = level;
    EXPECT_NO_THROW(o.Check()) << "level " << level;
  }
  o.raycast_level = o.pyramid.levels;
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("fusion.raycast_level: is 3"), std::string::npos);
  o.raycast_level = -1;
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("fusion.raycast_level: is -1"), std::string::npos);
  o.raycast_level = 1;
  o.pyramid.levels = 1;
  o.icp.levels = 1;
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("fusion.raycast_level: is 1"), std::string::npos);
}

}  // namespace
}  // namespace aquatof
