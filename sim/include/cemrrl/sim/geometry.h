// 2-D vector maths for the simulator (double precision, header-only, no allocation).
#pragma once

#include <cmath>

namespace cemrrl::sim {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  constexpr Vec2() = default;
  constexpr Vec2(double x_, double y_) : x(x_), y(y_) {}

  constexpr Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
  constexpr Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
  constexpr Vec2 operator-() const { return {-x, -y}; }
  constexpr Vec2 operator*(double s) const { return {x * s, y * s}; }
  constexpr Vec2 operator/(double s) const { return {x / s, y / s}; }
  constexpr Vec2& operator+=(Vec2 o) { x += o.x; y += o.y; return *this; }
  constexpr Vec2& operator-=(Vec2 o) { x -= o.x; y -= o.y; return *this; }
  constexpr Vec2& operator*=(double s) { x *= s; y *= s; return *this; }
  constexpr bool operator==(const Vec2&) const = default;
};

constexpr Vec2 operator*(double s, Vec2 v) { return {s * v.x, s * v.y}; }
constexpr double Dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
// 2-D cross product (z of a × b); > 0 when b is counter-clockwise of a.
constexpr double Det(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
constexpr double AbsSq(Vec2 v) { return Dot(v, v); }
inline double Norm(Vec2 v) { return std::sqrt(AbsSq(v)); }
// Unit vector; the zero vector stays zero.
inline Vec2 Normalized(Vec2 v) {
  const double n = Norm(v);
  return n > 0.0 ? v / n : Vec2{};
}
// Rotation of v by angle a (radians, counter-clockwise).
inline Vec2 Rotate(Vec2 v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}
// Clip v to norm <= max_norm.
inline Vec2 ClipNorm(Vec2 v, double max_norm) {
  const double n2 = AbsSq(v);
  return n2 > max_norm * max_norm ? v * (max_norm / std::sqrt(n2)) : v;
}
inline bool IsFinite(Vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

// Minimum over s in [0, 1] of |p + s·d| (closest approach of two agents moving at
// constant velocity over one step: p = relative position, d = relative displacement).
inline double MinDistanceOverStep(Vec2 p, Vec2 d) {
  const double dd = AbsSq(d);
  double s = dd > 0.0 ? -Dot(p, d) / dd : 0.0;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  return Norm(p + d * s);
}

}  // namespace cemrrl::sim
