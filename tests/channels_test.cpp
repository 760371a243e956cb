// Typed channel ids (tof/core/channel_id.h) against the channel table the docs and meta.json
// are made from, and the frame's typed accessors.
#include <gtest/gtest.h>

#include <stdexcept>

#include "tof/core/channel_id.h"
#include "tof/core/channel_name.h"
#include "tof/core/channels.h"
#include "tof/core/frame.h"

namespace tof {
namespace {

template <class Id>
void expect_described(Id id) {
  SCOPED_TRACE(id.name);
  const auto info = describe_channel(id.name);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->dtype, id.dtype);
  EXPECT_EQ(info->components, id.components);
  EXPECT_TRUE(is_channel_name(id.name));
}

template <class T>
void expect_described(IndexedChannelId<T> id) {
  SCOPED_TRACE(id.pattern);
  EXPECT_TRUE(is_channel_name(id.pattern));
  for (size_t i : {0, 3, 11}) {
    const auto info = describe_channel(id.name(i));
    ASSERT_TRUE(info.has_value());
    EXPECT_EQ(info->dtype, id.dtype);
    EXPECT_EQ(info->components, 1);
  }
}

TEST(ChannelIds, EveryIdIsDescribedWithItsTypeAndComponents) {
  using namespace channel;
  expect_described(tap_a), expect_described(tap_b), expect_described(phase);
  expect_described(saturated), expect_described(transient);
  expect_described(intensity), expect_described(amplitude), expect_described(distance);
  expect_described(depth), expect_described(valid), expect_described(distance_sigma);
  expect_described(gt_distance), expect_described(gt_depth), expect_described(gt_normal);
  expect_described(object_id), expect_described(part_id), expect_described(reflectivity);
  expect_described(flow), expect_described(scene_flow);
  // The table's every row has an id of the same name (a row added without one would be read by
  // literal names again).
  for (const ChannelInfo& row : channel_table())
    EXPECT_TRUE(row.name == intensity.name || row.name == amplitude.name || row.name == distance.name ||
                row.name == depth.name || row.name == valid.name || row.name == gt_distance.name ||
                row.name == gt_depth.name || row.name == gt_normal.name || row.name == object_id.name ||
                row.name == reflectivity.name)
        << row.name;
}

TEST(ChannelIds, IndexedNamesAndTheirIndices) {
  EXPECT_EQ(channel::tap_a.name(7), "tap_a_7");
  EXPECT_EQ(channel::phase.name(12), "phase_12");
  EXPECT_EQ(channel::tap_b.index_of("tap_b_12"), 12);
  EXPECT_EQ(channel::tap_b.index_of("tap_b_0"), 0);
  EXPECT_EQ(channel::tap_b.index_of("tap_b_"), -1);
  EXPECT_EQ(channel::tap_b.index_of("tap_b_x"), -1);
  EXPECT_EQ(channel::tap_b.index_of("tap_b_12345"), -1);  // more than four digits
  EXPECT_TRUE(channel::tap_b.names("tap_b_0"));
  EXPECT_FALSE(channel::tap_b.names("tap_a_0"));
  EXPECT_EQ(channel::tap_b.index_of("tap_a_1"), -1);
  EXPECT_EQ(channel::phase.index_of("phases_1"), -1);
  EXPECT_TRUE(is_indexed_pattern("x_<i>"));
  EXPECT_FALSE(is_indexed_pattern("<i>"));
  EXPECT_FALSE(is_indexed_pattern("x_<i>_y"));
  EXPECT_EQ(indexed_name("my_out_<i>", 4), "my_out_4");
}

TEST(ChannelIds, FrameAccessorsCheckPresenceAndType) {
  Frame frame;
  uint8_t* valid = frame.add(channel::valid, 3, 2);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(valid[i], 0);  // add() zeroes
  EXPECT_EQ(frame.channels.at("valid").dtype, DType::u8);
  EXPECT_EQ(frame.at(channel::valid), valid);
  EXPECT_EQ(frame.find(channel::distance), nullptr);
  try {
    frame.at(channel::distance);
    ADD_FAILURE() << "a missing channel was found";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("'distance'"), std::string::npos) << e.what();
  }
  // A channel of the id's name but another element type (a plugin's, say) is refused.
  frame.add("amplitude", DType::i32, 3, 2);
  EXPECT_THROW(frame.at(channel::amplitude), std::logic_error);
  EXPECT_THROW(frame.find(channel::amplitude), std::logic_error);

  const float* normal = frame.add(channel::gt_normal, 3, 2);
  EXPECT_EQ(normal, frame.channels.at("gt_normal").data<float>());
  EXPECT_EQ(frame.channels.at("gt_normal").components, 3);
  EXPECT_THROW(frame.add(channel::transient, 3, 2), std::logic_error);  // its bins are given
  frame.add(channel::transient, 3, 2, 5);
  EXPECT_EQ(frame.channels.at("transient").element_count(), 30u);

  float* tap = frame.add(channel::tap_b, 4, 3, 2);
  EXPECT_TRUE(frame.has("tap_b_4"));
  EXPECT_EQ(frame.at(channel::tap_b, 4), tap);
  EXPECT_THROW(frame.at(channel::tap_a, 4), std::out_of_range);
}

}  // namespace
}  // namespace tof
