#pragma once
// Height fields of n x n quads (2 n^2 triangles) written as binary PLY: the benchmarks' models.
#include <array>
#include <cmath>
#include <fstream>
#include <string>

namespace tof_bench {

// The field's vertex (i, j), 0 <= i, j <= quads, as x, y, z; vertices row by row, two
// triangles per quad.
template <class Vertex>
void write_height_field_ply(const std::string& path, int quads, Vertex&& vertex) {
  const int n = quads + 1;
  std::ofstream f(path, std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\nelement vertex " << n * n
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << 2 * quads * quads
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::array<float, 3> p = vertex(i, j);
      f.write(reinterpret_cast<const char*>(p.data()), sizeof p);
    }
  for (int j = 0; j < quads; ++j)
    for (int i = 0; i < quads; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      const int triangles[2][3] = {{a, b, c}, {a, c, d}};
      for (const auto& t : triangles) {
        const unsigned char three = 3;
        f.write(reinterpret_cast<const char*>(&three), 1);
        f.write(reinterpret_cast<const char*>(t), sizeof t);
      }
    }
}

inline float grid_height(int i, int j) { return 0.05f * float(std::sin(i * 0.05) * std::cos(j * 0.07)); }

// The load and edit benchmarks' field over the unit square (quads = 708: 1,002,528 triangles).
inline void write_grid_ply(const std::string& path, int quads) {
  write_height_field_ply(path, quads, [&](int i, int j) {
    return std::array<float, 3>{i / float(quads), j / float(quads), grid_height(i, j)};
  });
}

}  // namespace tof_bench
