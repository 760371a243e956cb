#pragma once
// A height field of n x n quads (2 n^2 triangles; n = 708 gives 1,002,528) written as binary
// PLY, the benchmarks' large model.
#include <cmath>
#include <fstream>
#include <string>

namespace tof_bench {

inline float grid_height(int i, int j) { return 0.05f * float(std::sin(i * 0.05) * std::cos(j * 0.07)); }

inline void write_grid_ply(const std::string& path, int quads) {
  const int n = quads + 1;
  std::ofstream f(path, std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\nelement vertex " << n * n
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << 2 * quads * quads
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      float p[3] = {i / float(quads), j / float(quads), grid_height(i, j)};
      f.write(reinterpret_cast<char*>(p), sizeof p);
    }
  for (int j = 0; j < quads; ++j)
    for (int i = 0; i < quads; ++i) {
      int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      unsigned char three = 3;
      int t1[3] = {a, b, c}, t2[3] = {a, c, d};
      f.write(reinterpret_cast<char*>(&three), 1);
      f.write(reinterpret_cast<char*>(t1), sizeof t1);
      f.write(reinterpret_cast<char*>(&three), 1);
      f.write(reinterpret_cast<char*>(t2), sizeof t2);
    }
}

}  // namespace tof_bench
