#include "objrec/scansim/primitives.hpp"

#include <cmath>
#include <map>
#include <utility>

namespace objrec::scansim {

Mesh unitBox() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? 0.5f : -0.5f, i & 2 ? 0.5f : -0.5f, i & 4 ? 0.5f : -0.5f);
  // Two triangles per face; the ray caster does not care about the winding.
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

Mesh unitCylinder(int segments) {
  Mesh m;
  for (int k = 0; k < segments; ++k) {
    const double a = 2 * M_PI * k / segments;
    m.vertices.emplace_back(float(0.5 * std::cos(a)), float(0.5 * std::sin(a)), -0.5f);
    m.vertices.emplace_back(float(0.5 * std::cos(a)), float(0.5 * std::sin(a)), 0.5f);
  }
  const int bottom = int(m.vertices.size()), top = bottom + 1;
  m.vertices.emplace_back(0.f, 0.f, -0.5f);
  m.vertices.emplace_back(0.f, 0.f, 0.5f);
  for (int k = 0; k < segments; ++k) {
    const int a = 2 * k, b = 2 * ((k + 1) % segments);
    m.triangles.emplace_back(a, b, b + 1);
    m.triangles.emplace_back(a, b + 1, a + 1);
    m.triangles.emplace_back(bottom, b, a);
    m.triangles.emplace_back(top, a + 1, b + 1);
  }
  return m;
}

Mesh unitSphere(int levels) {
  const float t = float((1.0 + std::sqrt(5.0)) / 2.0);
  Mesh m;
  m.vertices = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& v : m.vertices) v.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto middle = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      return mid[key] = int(m.vertices.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : m.triangles) {
      const int a = middle(tri[0], tri[1]), b = middle(tri[1], tri[2]), c = middle(tri[2], tri[0]);
      next.emplace_back(tri[0], a, c);
      next.emplace_back(tri[1], b, a);
      next.emplace_back(tri[2], c, b);
      next.emplace_back(a, b, c);
    }
    m.triangles.swap(next);
  }
  for (auto& v : m.vertices) v *= 0.5f;
  return m;
}

}  // namespace objrec::scansim
