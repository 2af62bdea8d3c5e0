// The tracked method's link between windows decoded on several threads (pipeline/src
// order_chain.h): window n sees exactly window n - 1's coordinates, and only when n - 1's newest
// frame came just before its own; every window waits for the one before it.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "order_chain.h"

namespace fringe {
namespace {

Image<float> filled(float value) {
  Image<float> image(4, 3);
  image.fill(value);
  return image;
}

TEST(OrderChain, WindowNSeesWindowNMinusOneOnlyWhenItsFramesFollowOn) {
  pipeline::OrderChain chain(4, 3);
  EXPECT_TRUE(chain.previous(0, 10).empty()) << "the first window has nothing before it";
  const Image<float> first = filled(7.0f);
  chain.publish(0, 10, first.cview());
  const auto seen = chain.previous(1, 11);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.at(2, 1), 7.0f);
  chain.publish(1, 11, {});  // window 1 gave no coordinates
  EXPECT_TRUE(chain.previous(2, 12).empty()) << "an empty window is no prior";
  chain.publish(2, 12, filled(9.0f).cview());
  EXPECT_TRUE(chain.previous(3, 15).empty()) << "frames 13 and 14 were lost: a stale prior";
  chain.publish(3, 15, filled(5.0f).cview());
  const Image<float> wrong_size(2, 2);
  EXPECT_FALSE(chain.previous(4, 16).empty());
  chain.publish(4, 16, wrong_size.cview());
  EXPECT_TRUE(chain.previous(5, 17).empty()) << "coordinates of another size are no prior";
}

TEST(OrderChain, AWindowWaitsForTheOneBeforeIt) {
  pipeline::OrderChain chain(4, 3);
  chain.publish(0, 1, filled(1.0f).cview());
  std::atomic<bool> returned{false};
  float value = 0.0f;
  std::thread later([&] {
    const auto seen = chain.previous(2, 3);  // window 1 has not published yet
    value = seen.empty() ? -1.0f : seen.at(0, 0);
    returned = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(returned.load()) << "window 2 must wait for window 1";
  chain.publish(1, 2, filled(2.0f).cview());
  later.join();
  EXPECT_EQ(value, 2.0f);
}

}  // namespace
}  // namespace fringe
