// tof::NameMap and tof::Function, the plugin interface's own containers (they keep
// tof/sensor/stage.h free of <map> and <functional>): they must behave as the std types did
// where the code relies on it.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "tof/core/function.h"
#include "tof/core/name_map.h"

namespace {

using tof::Function;
using tof::NameMap;

std::vector<std::string> names_of(const NameMap<int>& m) {
  std::vector<std::string> out;
  for (const auto& [name, value] : m) out.push_back(name);
  return out;
}

TEST(NameMap, IteratesInNameOrderWhateverTheInsertionOrder) {
  NameMap<int> m;
  for (const char* name : {"phase_1", "amplitude", "tap_a_0", "distance", "phase_0", "Z"}) m[name] = 1;
  EXPECT_EQ(names_of(m), (std::vector<std::string>{"Z", "amplitude", "distance", "phase_0", "phase_1", "tap_a_0"}));
  EXPECT_EQ(m.size(), 6u);
}

TEST(NameMap, ReferencesStayValidWhenOthersAreAddedOrErased) {
  NameMap<std::vector<float>> m;
  std::vector<float>& kept = m["m"];
  kept.assign(3, 2.0f);
  const float* data = kept.data();
  // Names before and after "m" ("a0".."a99", "z0".."z99"), then every other one erased.
  auto name = [](char first, int i) { return std::string(1, first).append(std::to_string(i)); };
  for (int i = 0; i < 100; ++i) m[name(i % 2 ? 'z' : 'a', i)].assign(10, float(i));
  for (int i = 0; i < 100; i += 4) m.erase(name('a', i));
  EXPECT_EQ(&m.at("m"), &kept);
  EXPECT_EQ(m.at("m").data(), data);
  EXPECT_EQ(m.size(), 76u);
}

TEST(NameMap, LooksUpAddsAndReplacesAsStdMapDoes) {
  NameMap<int> m{{"b", 2}, {"a", 1}};
  EXPECT_EQ(m.count("a"), 1u);
  EXPECT_EQ(m.count("c"), 0u);
  EXPECT_TRUE(m.find("c") == m.end());
  EXPECT_EQ(m.find("b")->second, 2);
  EXPECT_THROW(m.at("c"), std::out_of_range);
  EXPECT_FALSE(m.emplace("a", 5).second);  // emplace keeps what is there
  EXPECT_EQ(m.at("a"), 1);
  EXPECT_FALSE(m.insert_or_assign("a", 5).second);  // insert_or_assign replaces it
  EXPECT_EQ(m.at("a"), 5);
  EXPECT_EQ(m["new"], 0);  // operator[] adds a value-initialised one
  EXPECT_EQ(m.erase("new"), 1u);
  EXPECT_EQ(m.erase("new"), 0u);
  const NameMap<int> copy = m;
  m["a"] = 7;
  EXPECT_EQ(copy.at("a"), 5);  // a copy is deep
  EXPECT_FALSE(copy == m);
  EXPECT_EQ(m.erase(m.find("a"))->first, "b");
}

TEST(Function, OwnsAndCopiesItsCallable) {
  std::vector<int> calls;
  Function<int(int)> add_two = [&calls, two = 2](int x) {
    calls.push_back(x);
    return x + two;
  };
  const Function<int(int)> copy = add_two;
  Function<int(int)> moved = std::move(add_two);
  EXPECT_FALSE(add_two);  // NOLINT(bugprone-use-after-move): a moved-from Function is empty
  EXPECT_EQ(copy(1), 3);
  EXPECT_EQ(moved(5), 7);
  EXPECT_EQ(calls, (std::vector<int>{1, 5}));
  Function<void()> empty;
  EXPECT_FALSE(empty);
  empty = [&calls] { calls.clear(); };
  ASSERT_TRUE(empty);
  empty();
  EXPECT_TRUE(calls.empty());
  // A callable whose result converts to R, and one taking its argument by reference.
  const Function<double(const std::string&)> length = [](const std::string& s) { return s.size(); };
  EXPECT_EQ(length("four"), 4.0);
  Function<void(std::string&)> append = [](std::string& s) { s += "!"; };
  std::string text = "hi";
  append(text);
  EXPECT_EQ(text, "hi!");
}

}  // namespace
