#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "test_util.h"
#include "tof/io/atomic_file.h"
#include "tof/core/npy.h"
#include "tof/io/output.h"

using namespace tof;

TEST(Npy, HeaderFollowsTheFormatSpecification) {
  Channel c(DType::f32, 3, 2);
  for (int i = 0; i < 6; ++i) c.data<float>()[i] = float(i);
  std::string npy = encode_npy(c);
  ASSERT_EQ(npy.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const size_t header_len = uint8_t(npy[8]) | (uint8_t(npy[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);  // the data starts 64-byte aligned
  std::string header = npy.substr(10, header_len);
  EXPECT_NE(header.find("'descr': '<f4'"), std::string::npos);
  EXPECT_NE(header.find("'shape': (2, 3)"), std::string::npos);
  EXPECT_EQ(header.back(), '\n');
  ASSERT_EQ(npy.size(), 10 + header_len + 6 * 4);
  float third;
  std::memcpy(&third, npy.data() + 10 + header_len + 2 * 4, 4);
  EXPECT_EQ(third, 2.0f);

  Channel v(DType::f32, 4, 5, 3);
  EXPECT_NE(encode_npy(v).find("'shape': (5, 4, 3)"), std::string::npos);
  EXPECT_NE(encode_npy(Channel(DType::i32, 1, 1)).find("'<i4'"), std::string::npos);
  EXPECT_NE(encode_npy(Channel(DType::u8, 1, 1)).find("'|u1'"), std::string::npos);
}

TEST(AtomicFile, WritesCompletelyAndLeavesNoTemporary) {
  test::TempDir dir;
  std::string path = dir.path() + "/a.bin";
  write_file_atomically(path, "hello");
  write_file_atomically(path, "replaced");
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "replaced");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  // A folder that does not exist is an error naming the path, not a crash.
  EXPECT_THROW(write_file_atomically(dir.path() + "/missing/x.bin", "x"), RuntimeError);
}

// A file written from pieces is their concatenation (empty pieces, a piece of 8 MB that a
// single writev may not take at once), and the npy writer's header + bytes equal encode_npy.
TEST(AtomicFile, PiecesAreWrittenInOrder) {
  test::TempDir dir;
  auto read = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  std::string big(8u << 20, '\0');
  for (size_t i = 0; i < big.size(); ++i) big[i] = char(i * 2654435761u >> 24);
  write_file_atomically(dir.path() + "/p.bin", {"head", "", big, "tail"});
  EXPECT_TRUE(read(dir.path() + "/p.bin") == "head" + big + "tail");
  write_file_atomically(dir.path() + "/e.bin", std::initializer_list<std::string_view>{});
  EXPECT_EQ(read(dir.path() + "/e.bin"), "");
  Channel c(DType::f32, 5, 3);
  for (int i = 0; i < 15; ++i) c.data<float>()[i] = float(i) / 7;
  EXPECT_EQ(npy_header(c) + std::string(reinterpret_cast<const char*>(c.bytes.data()), c.bytes.size()), encode_npy(c));
}

TEST(OutputDirectory, LayoutAndCompleteness) {
  test::TempDir dir;
  OutputDirectory out(dir.path() + "/out", {"gt_depth", "object_id"});
  out.prepare();
  EXPECT_FALSE(out.frame_complete(3));
  Frame f;
  f.index = 3;
  f.add("gt_depth", DType::f32, 2, 2);
  f.add("object_id", DType::i32, 2, 2);
  f.add("unused", DType::u8, 2, 2);
  out.write_frame(f);
  EXPECT_TRUE(std::filesystem::exists(dir.path() + "/out/gt_depth/000003.npy"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() + "/out/object_id/000003.npy"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/out/unused"));
  EXPECT_TRUE(out.frame_complete(3));
}
