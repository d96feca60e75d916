#include "objrec/datagen/shapes.hpp"

#include "objrec/datagen/random.hpp"

#include "objrec/error.hpp"

#include <cmath>
#include <cstdint>
#include <map>
#include <random>

namespace objrec::datagen {
namespace {

constexpr float kPi = 3.14159265358979f;
using V2 = Eigen::Vector2f;
using V3 = Eigen::Vector3f;

Eigen::Isometry3f at(float x, float y, float z) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.translation() = V3(x, y, z);
  return T;
}
Eigen::Isometry3f atRot(float x, float y, float z, const V3& axis, float angle) {
  Eigen::Isometry3f T = at(x, y, z);
  T.linear() = Eigen::AngleAxisf(angle, axis.normalized()).toRotationMatrix();
  return T;
}

double signedArea(const std::vector<V2>& poly) {
  double a = 0;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const V2& p = poly[i];
    const V2& q = poly[(i + 1) % n];
    a += double(p.x()) * q.y() - double(q.x()) * p.y();
  }
  return a / 2;
}

float cross2(const V2& a, const V2& b, const V2& c) { return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x(); }

/// Ear clipping of a simple counter-clockwise polygon; returns index triples.
std::vector<Eigen::Vector3i> earClip(const std::vector<V2>& poly) {
  std::vector<int> idx(poly.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::vector<Eigen::Vector3i> tris;
  std::size_t guard = 0;
  while (idx.size() > 3 && guard++ < 10 * poly.size() * poly.size()) {
    bool clipped = false;
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const int a = idx[(i + idx.size() - 1) % idx.size()], b = idx[i], c = idx[(i + 1) % idx.size()];
      if (cross2(poly[a], poly[b], poly[c]) <= 1e-12f) continue;  // reflex or degenerate corner
      bool contains = false;
      for (int j : idx) {
        if (j == a || j == b || j == c) continue;
        if (cross2(poly[a], poly[b], poly[j]) >= 0 && cross2(poly[b], poly[c], poly[j]) >= 0 &&
            cross2(poly[c], poly[a], poly[j]) >= 0) {
          contains = true;
          break;
        }
      }
      if (contains) continue;
      tris.emplace_back(a, b, c);
      idx.erase(idx.begin() + static_cast<long>(i));
      clipped = true;
      break;
    }
    if (!clipped) break;  // not simple: give up on the rest rather than loop
  }
  if (idx.size() == 3) tris.emplace_back(idx[0], idx[1], idx[2]);
  return tris;
}

/// Dimension source for one shape: nominal values for variant 0, jittered ones for variants k >= 1.
class Dims {
 public:
  Dims(const std::string& shape, int variant, float variation)
      : rng_(seedFor(hashName(shape), static_cast<std::uint64_t>(variant))),
        variation_(variant == 0 ? 0.f : variation) {}
  /// `nominal` scaled by a factor in [1 - variation, 1 + variation].
  float operator()(float nominal) {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    const float f = u(rng_);  // always drawn, so later dimensions do not depend on the variation
    return nominal * (1.f + variation_ * f);
  }

 private:
  std::mt19937_64 rng_;
  float variation_;
};

// ---- Catalogue builders. Each builds around a convenient origin; makeShape centres the result. ----

Mesh boxShape(Dims& d, float sx, float sy, float sz) { return makeBox(d(sx), d(sy), d(sz)); }

Mesh bottle(Dims& d) {
  const float r = d(0.036f), body = d(0.17f), shoulder = d(0.05f), rn = d(0.013f), neck = d(0.035f), cap = d(0.02f);
  std::vector<V2> p{{0, 0}, {r * 0.92f, 0}, {r, 0.006f}};
  p.emplace_back(r, body);
  for (int i = 1; i <= 10; ++i) {  // smooth shoulder (cosine blend from body radius to neck radius)
    const float s = i / 10.f;
    p.emplace_back(rn + (r - rn) * 0.5f * (1 + std::cos(kPi * s)), body + shoulder * s);
  }
  p.emplace_back(rn, body + shoulder + neck);
  p.emplace_back(rn * 1.25f, body + shoulder + neck);  // cap, a little wider than the neck
  p.emplace_back(rn * 1.25f, body + shoulder + neck + cap);
  p.emplace_back(0, body + shoulder + neck + cap);
  return makeLathe(p);
}

Mesh can(Dims& d) {
  const float r = d(0.033f), h = d(0.122f);
  return makeLathe({{0, 0.003f}, {r * 0.85f, 0}, {r, 0.01f}, {r, h - 0.012f}, {r * 0.9f, h - 0.003f},
                    {r * 0.9f, h}, {r * 0.82f, h}, {r * 0.82f, h - 0.004f}, {0, h - 0.004f}});
}

/// Open-topped vessel: outer wall radius r0 (bottom) to r1 (top), wall thickness w, floor f.
Mesh vessel(float r0, float r1, float h, float w, float f) {
  return makeLathe({{0, 0}, {r0, 0}, {r1, h}, {r1 - w, h}, {r0 - w + (r1 - r0) * f / h, f}, {0, f}});
}

Mesh mug(Dims& d) {
  const float r = d(0.041f), h = d(0.096f), w = 0.005f;
  Mesh m = vessel(r, r, h, w, 0.008f);
  const float R = d(0.030f), rt = d(0.0075f);
  // Handle: a torus arc in the xz plane whose ends sit inside the wall.
  Mesh handle = makeTorus(R, rt, 48, 16, -0.55f * kPi, 0.55f * kPi);
  appendMesh(m, handle, atRot(r - 0.004f, 0, h * 0.52f, V3::UnitX(), kPi / 2));
  return m;
}

Mesh cup(Dims& d) { return vessel(d(0.031f), d(0.043f), d(0.105f), 0.004f, 0.007f); }

Mesh bowl(Dims& d) {
  const float R = d(0.085f), h = d(0.062f), w = 0.005f, foot_r = R * 0.45f, foot = 0.008f;
  std::vector<V2> p{{0, 0}, {foot_r, 0}, {foot_r, foot}};
  const int n = 14;
  for (int i = 0; i <= n; ++i) {  // outer wall: quarter ellipse from the foot to the rim
    const float a = (kPi / 2) * i / n;
    p.emplace_back(foot_r + (R - foot_r) * std::sin(a), foot + (h - foot) * (1 - std::cos(a)));
  }
  p.emplace_back(R - w, h);
  for (int i = n; i >= 0; --i) {  // inner wall back down
    const float a = (kPi / 2) * i / n;
    p.emplace_back((R - w) * std::sin(a), foot + w + (h - foot - w) * (1 - std::cos(a)));
  }
  p.back().x() = 0;
  return makeLathe(p);
}

/// Outline rotation helper: an extrusion of an (x, z) outline along y, centred in y.
Mesh extrudeXZ(const std::vector<V2>& outline, float thickness) {
  Mesh m = makeExtrusion(outline, -thickness / 2, thickness / 2);
  Eigen::Affine3f T = Eigen::Affine3f::Identity();
  T.linear() << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // (x, y, z) -> (x, -z, y): outline y becomes world z
  transformMesh(m, T);
  return m;
}

Mesh hammer(Dims& d) {
  const float L = d(0.28f), rh = d(0.014f);
  Mesh m = makeCylinder(rh, L, 48);  // handle along z, centred at 0
  const float top = L / 2, bx = d(0.032f), by = d(0.026f), bz = d(0.034f);
  appendMesh(m, makeBox(bx, by, bz), at(0, 0, top));
  const float face_len = d(0.045f), face_r = d(0.015f);
  appendMesh(m, makeCylinder(face_r, face_len, 48), atRot(-bx / 2 - face_len / 2 + 0.002f, 0, top, V3::UnitY(), kPi / 2));
  // Claw: a tapered, downward-curving wedge in the xz plane, extruded along y.
  const float cl = d(0.07f);
  std::vector<V2> claw{{0, bz / 2}, {cl * 0.6f, bz * 0.2f}, {cl, -bz * 0.5f}, {cl * 0.95f, -bz * 0.65f},
                       {cl * 0.5f, -bz * 0.1f}, {0, -bz / 2}};
  appendMesh(m, extrudeXZ(claw, by * 0.8f), at(bx / 2 - 0.002f, 0, top));
  return m;
}

Mesh wrench(Dims& d) {
  const float L = d(0.17f), w = d(0.022f), t = d(0.006f);
  Mesh m = makeBox(L, w, t);
  // Ring end (+x): an annulus, a little thicker than the bar.
  const float ro = d(0.018f), ri = ro * 0.55f, tr = t * 1.4f;
  appendMesh(m, makeLathe({{ri, -tr / 2}, {ro, -tr / 2}, {ro, tr / 2}, {ri, tr / 2}, {ri, -tr / 2}}, 48),
             at(L / 2 + ro * 0.6f, 0, 0));
  // Open jaw (-x): a C-shaped outline opening towards -x, rotated 15 degrees as on real spanners.
  const float jr = d(0.02f), gap = jr * 0.5f;
  std::vector<V2> jaw;
  const float a0 = std::asin(gap / jr);
  for (int i = 0; i <= 20; ++i) {  // outer arc from the upper lip round the back to the lower lip
    const float a = a0 + (2 * kPi - 2 * a0) * i / 20.f;
    jaw.emplace_back(-jr * std::cos(a), jr * std::sin(a));
  }
  jaw.emplace_back(-jr * 0.2f, -gap);
  jaw.emplace_back(-jr * 0.2f, gap);
  for (auto& p : jaw) p = Eigen::Rotation2Df(0.26f) * p;
  appendMesh(m, makeExtrusion(jaw, -t * 0.6f, t * 0.6f), at(-L / 2 - jr * 0.55f, 0, 0));
  return m;
}

Mesh sprayBottle(Dims& d) {
  const float bx = d(0.09f), by = d(0.055f), bh = d(0.165f);
  Mesh m = makeExtrusion(roundedRectangle(bx, by, by * 0.45f), 0, bh);
  const float rn = d(0.015f), nh = d(0.025f);
  appendMesh(m, makeCylinder(rn, nh, 48), at(0, 0, bh + nh / 2));
  // Trigger head: a block overhanging towards +x, a nozzle at its front, a trigger hanging below it.
  const float hx = d(0.075f), hy = d(0.032f), hz = d(0.045f);
  const float hz0 = bh + nh;
  appendMesh(m, makeBox(hx, hy, hz), at(hx / 2 - rn, 0, hz0 + hz / 2));
  appendMesh(m, makeCylinder(0.006f, 0.016f, 24), atRot(hx - rn + 0.007f, 0, hz0 + hz * 0.7f, V3::UnitY(), kPi / 2));
  appendMesh(m, makeBox(0.012f, 0.016f, d(0.045f)), atRot(hx - rn - 0.018f, 0, hz0 - 0.012f, V3::UnitY(), -0.3f));
  return m;
}

Mesh detergentBottle(Dims& d) {
  const float bx = d(0.12f), by = d(0.075f), bh = d(0.21f);
  Mesh m = makeExtrusion(roundedRectangle(bx, by, by * 0.3f), 0, bh);
  // Handle loop over the rear half of the top, and the spout cap off-centre at the front.
  const float R = bx * 0.22f, rt = d(0.011f);
  appendMesh(m, makeTorus(R, rt, 48, 16, 0.0f, kPi), atRot(-bx * 0.22f, 0, bh - 0.004f, V3::UnitX(), kPi / 2));
  const float rc = d(0.019f), hc = d(0.03f);
  appendMesh(m, makeCylinder(rc, hc, 48), at(bx * 0.28f, 0, bh + hc / 2 - 0.002f));
  return m;
}

Mesh cone(Dims& d) {
  const float r = d(0.06f), h = d(0.16f);
  return makeLathe({{0, 0}, {r, 0}, {r * 0.96f, 0.006f}, {0, h}});
}

Mesh torus(Dims& d) { return makeTorus(d(0.068f), d(0.026f), 72, 32); }

Mesh ball(Dims& d) { return makeSphere(d(0.065f), 48); }

Mesh pyramid(Dims& d) {
  const float a = d(0.15f), h = d(0.12f);
  return makeLathe({{0, 0}, {a / std::sqrt(2.f), 0}, {0, h}}, 4, kPi / 4);
}

Mesh lBracket(Dims& d) {
  const float a = d(0.13f), b = d(0.085f), t = d(0.014f), w = d(0.045f);
  return extrudeXZ({{0, 0}, {a, 0}, {a, t}, {t, t}, {t, b}, {0, b}}, w);
}

Mesh drill(Dims& d) {
  const float rb = d(0.032f), lb = d(0.16f);
  Mesh m = makeCylinder(rb, lb, 48);
  transformMesh(m, Eigen::Affine3f(Eigen::AngleAxisf(kPi / 2, V3::UnitY())));  // motor body along x
  const float lc = d(0.045f);
  appendMesh(m, makeLathe({{0, 0}, {rb * 0.7f, 0}, {rb * 0.5f, lc * 0.4f}, {rb * 0.45f, lc}, {0.004f, lc},
                           {0.004f, lc + 0.04f}, {0, lc + 0.04f}}, 48),
             atRot(lb / 2, 0, 0, V3::UnitY(), kPi / 2));  // chuck and bit towards +x
  const float hx = d(0.042f), hy = d(0.036f), hl = d(0.12f);
  appendMesh(m, makeBox(hx, hy, hl), atRot(-lb * 0.18f, 0, -hl / 2 - rb * 0.6f, V3::UnitY(), 0.28f));
  appendMesh(m, makeBox(d(0.085f), d(0.065f), d(0.04f)), at(-lb * 0.18f + 0.012f, 0, -hl - rb * 0.7f));
  return m;
}

Mesh mallet(Dims& d) {
  const float L = d(0.25f), rh = d(0.012f);
  Mesh m = makeCylinder(rh, L, 48);
  const float rr = d(0.035f), hl = d(0.11f);
  appendMesh(m, makeCylinder(rr, hl, 48), atRot(0, 0, L / 2, V3::UnitY(), kPi / 2));
  return m;
}

Mesh screwdriver(Dims& d) {
  const float rh = d(0.016f), lh = d(0.10f), rs = d(0.0035f), ls = d(0.11f);
  std::vector<V2> p{{0, 0}, {rh * 0.7f, 0}, {rh, 0.01f}};
  for (int i = 1; i <= 8; ++i) p.emplace_back(rh * (i % 2 ? 0.92f : 1.f), 0.01f + (lh - 0.025f) * i / 8.f);  // grip rings
  p.insert(p.end(), {{rh * 0.8f, lh - 0.008f}, {rh * 0.45f, lh}, {rs, lh}, {rs, lh + ls}, {0, lh + ls}});
  Mesh m = makeLathe(p, 48);
  appendMesh(m, makeBox(0.0015f, rs * 2.2f, 0.012f), at(0, 0, lh + ls + 0.004f));  // flat tip
  return m;
}

using Builder = Mesh (*)(Dims&);
struct Entry {
  ShapeInfo info;
  Builder build;
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> e{
      {{"cereal_box", "box 0.19 x 0.07 x 0.28 m", "d2"}, [](Dims& d) { return boxShape(d, 0.19f, 0.07f, 0.28f); }},
      {{"book", "flat box 0.17 x 0.035 x 0.24 m (near-confuser of cereal_box)", "d2"},
       [](Dims& d) { return boxShape(d, 0.17f, 0.035f, 0.24f); }},
      {{"tea_box", "box 0.16 x 0.085 x 0.075 m", "d2"}, [](Dims& d) { return boxShape(d, 0.16f, 0.085f, 0.075f); }},
      {{"cube", "cube 0.12 m", "octahedral"}, [](Dims& d) { const float a = d(0.12f); return makeBox(a, a, a); }},
      {{"bottle", "bottle: cylinder, rounded shoulder, neck and cap, 0.27 m tall", "revolution_z"}, bottle},
      {{"can", "drinks can with rims, r 0.033 m, 0.12 m tall", "revolution_z"}, can},
      {{"mug", "open mug with inner wall and a handle, r 0.041 m"}, mug},
      {{"cup", "tapered open cup without handle (near-confuser of mug and can)", "revolution_z"}, cup},
      {{"bowl", "bowl with foot ring and inner wall, r 0.085 m", "revolution_z"}, bowl},
      {{"hammer", "claw hammer: round handle, head with face and curved claw, 0.30 m"}, hammer},
      {{"wrench", "flat spanner with ring end and open jaw, 0.23 m"}, wrench},
      {{"spray_bottle", "rounded flat bottle with a trigger head overhanging one side"}, sprayBottle},
      {{"detergent_bottle", "flat bottle with a handle loop and an off-centre cap"}, detergentBottle},
      {{"cone", "cone r 0.06 m, 0.16 m tall", "revolution_z"}, cone},
      {{"torus", "ring R 0.068 m, tube r 0.026 m", "revolution_z+flip"}, torus},
      {{"ball", "sphere r 0.065 m (rotationally symmetric)", "sphere"}, ball},
      {{"pyramid", "square pyramid, base 0.15 m, 0.12 m tall", "c4_z"}, pyramid},
      {{"l_bracket", "L-shaped angle bracket 0.13 x 0.085 m, 0.045 m wide"}, lBracket},
      {{"drill", "cordless drill: motor body, chuck and bit, slanted grip, battery"}, drill},
      {{"mallet", "mallet: round handle, cylindrical head (near-confuser of hammer)", "c2_z"}, mallet},
      {{"screwdriver", "screwdriver: ribbed handle, thin shaft, flat tip, 0.22 m", "c2_z"}, screwdriver},
  };
  return e;
}

const Entry* findEntry(const std::string& base) {
  for (const auto& e : entries())
    if (e.info.name == base) return &e;
  return nullptr;
}

}  // namespace

// ---- Primitives ----

Mesh makeBox(float sx, float sy, float sz) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1 ? 0.5f : -0.5f) * sx, (i & 2 ? 0.5f : -0.5f) * sy, (i & 4 ? 0.5f : -0.5f) * sz);
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

Mesh makeLathe(const std::vector<V2>& profile, int segments, float phase) {
  Mesh m;
  std::vector<int> first(profile.size());  // index of the first vertex of each ring (a pole has one vertex)
  for (std::size_t i = 0; i < profile.size(); ++i) {
    first[i] = static_cast<int>(m.vertices.size());
    const float r = profile[i].x(), z = profile[i].y();
    if (r <= 0) {
      m.vertices.emplace_back(0, 0, z);
      continue;
    }
    for (int k = 0; k < segments; ++k) {
      const float a = phase + 2 * kPi * k / segments;
      m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
    const bool pa = profile[i].x() <= 0, pb = profile[i + 1].x() <= 0;
    if (pa && pb) continue;
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      if (pa) {
        m.triangles.emplace_back(first[i], first[i + 1] + k, first[i + 1] + k1);
      } else if (pb) {
        m.triangles.emplace_back(first[i] + k, first[i + 1], first[i] + k1);
      } else {
        m.triangles.emplace_back(first[i] + k, first[i + 1] + k, first[i + 1] + k1);
        m.triangles.emplace_back(first[i] + k, first[i + 1] + k1, first[i] + k1);
      }
    }
  }
  return m;
}

Mesh makeCylinder(float radius, float height, int segments) {
  return makeLathe({{0, -height / 2}, {radius, -height / 2}, {radius, height / 2}, {0, height / 2}}, segments);
}

Mesh makeSphere(float radius, int segments) {
  std::vector<V2> p;
  const int rings = segments / 2;
  for (int i = 0; i <= rings; ++i) {
    const float a = -kPi / 2 + kPi * i / rings;
    p.emplace_back(i == 0 || i == rings ? 0.f : radius * std::cos(a), radius * std::sin(a));
  }
  return makeLathe(p, segments);
}

Mesh makeTorus(float R, float r, int major_segments, int minor_segments, float arc_start, float arc_end) {
  Mesh m;
  const bool closed = arc_end - arc_start >= 2 * kPi - 1e-4f;
  const int rings = closed ? major_segments : major_segments + 1;
  for (int i = 0; i < rings; ++i) {
    const float u = arc_start + (arc_end - arc_start) * i / major_segments;
    for (int k = 0; k < minor_segments; ++k) {
      const float v = 2 * kPi * k / minor_segments;
      const float rr = R + r * std::cos(v);
      m.vertices.emplace_back(rr * std::cos(u), rr * std::sin(u), r * std::sin(v));
    }
  }
  for (int i = 0; i < major_segments; ++i) {
    const int i1 = (i + 1) % rings;
    for (int k = 0; k < minor_segments; ++k) {
      const int k1 = (k + 1) % minor_segments;
      const int a = i * minor_segments + k, b = i1 * minor_segments + k, c = i1 * minor_segments + k1,
                dd = i * minor_segments + k1;
      m.triangles.emplace_back(a, b, c);
      m.triangles.emplace_back(a, c, dd);
    }
  }
  return m;
}

Mesh makeExtrusion(const std::vector<V2>& outline_in, float z0, float z1) {
  std::vector<V2> outline = outline_in;
  if (signedArea(outline) < 0) std::reverse(outline.begin(), outline.end());
  const int n = static_cast<int>(outline.size());
  Mesh m;
  for (const auto& p : outline) m.vertices.emplace_back(p.x(), p.y(), z0);
  for (const auto& p : outline) m.vertices.emplace_back(p.x(), p.y(), z1);
  for (const auto& t : earClip(outline)) {
    m.triangles.emplace_back(t[0], t[2], t[1]);           // bottom faces -z
    m.triangles.emplace_back(t[0] + n, t[1] + n, t[2] + n);  // top faces +z
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.emplace_back(i, j, j + n);
    m.triangles.emplace_back(i, j + n, i + n);
  }
  return m;
}

std::vector<V2> roundedRectangle(float sx, float sy, float rr, int corner_segments) {
  rr = std::min({rr, sx / 2 * 0.999f, sy / 2 * 0.999f});
  std::vector<V2> p;
  const V2 centres[4] = {{sx / 2 - rr, sy / 2 - rr}, {-sx / 2 + rr, sy / 2 - rr}, {-sx / 2 + rr, -sy / 2 + rr},
                         {sx / 2 - rr, -sy / 2 + rr}};
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i <= corner_segments; ++i) {
      const float a = kPi / 2 * (c + float(i) / corner_segments);
      p.push_back(centres[c] + rr * V2(std::cos(a), std::sin(a)));
    }
  return p;
}

// ---- Catalogue ----

const std::vector<ShapeInfo>& shapeCatalogue() {
  static const std::vector<ShapeInfo> infos = [] {
    std::vector<ShapeInfo> v;
    for (const auto& e : entries()) v.push_back(e.info);
    return v;
  }();
  return infos;
}

std::pair<std::string, int> splitVariantName(const std::string& name) {
  const auto pos = name.rfind("_v");
  if (pos != std::string::npos && pos + 2 < name.size() &&
      name.find_first_not_of("0123456789", pos + 2) == std::string::npos && name.size() - pos - 2 <= 6)
    return {name.substr(0, pos), std::stoi(name.substr(pos + 2))};
  return {name, 0};
}

const ShapeInfo* findShape(const std::string& name) {
  const Entry* e = findEntry(splitVariantName(name).first);
  return e ? &e->info : nullptr;
}

bool isCatalogueShape(const std::string& name) { return findEntry(splitVariantName(name).first) != nullptr; }

Mesh makeShape(const std::string& name, float variation) {
  const auto [base, variant] = splitVariantName(name);
  const Entry* e = findEntry(base);
  if (!e) {
    std::string all;
    for (const auto& s : shapeCatalogue()) all += (all.empty() ? "" : ", ") + s.name;
    throw Error(ErrorCode::NotFound, "unknown shape '" + name + "' (catalogue: " + all + ")");
  }
  Dims dims(base, variant, variation);
  Mesh m = e->build(dims);
  centreMesh(m);
  return m;
}

}  // namespace objrec::datagen
